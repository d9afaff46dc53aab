//! The web operator panel's server: the built page (drill_panel/dist) as static files,
//! `GET /api/config`, `POST /api/command` (one JSON command, answered with the graph's
//! `{success, message}`) and the `/api/live` WebSocket, which pushes the new samples, spectrum,
//! safety state and status as JSON at `panel.rate`. Every command and the live stream pass
//! [`Access::check`] first.

use crate::access::{Access, Denied};
use crate::command::{parse, Reply};
use crate::graph::{Job, Op, Outcome};
use crate::live::{Cursor, Live};
use axum::extract::ws::{Message, WebSocket, WebSocketUpgrade};
use axum::extract::{Query, State};
use axum::http::{HeaderMap, StatusCode};
use axum::response::{IntoResponse, Response};
use axum::routing::{get, post};
use axum::{Json, Router};
use drill_core::safety::Limits;
use serde_json::{json, Value};
use std::collections::HashMap;
use std::path::PathBuf;
use std::sync::{mpsc, Arc, Mutex};
use std::time::Duration;

#[derive(Clone)]
pub struct Panel {
    pub access: Access,
    pub limits: Limits,
    pub brake_max_force: f64,
    pub controller: String,
    pub plant: String,
    pub live: Arc<Mutex<Live>>,
    pub jobs: Arc<Mutex<mpsc::Sender<Job>>>,
    pub period: Duration,
    pub history: f64,
}

fn header<'a>(h: &'a HeaderMap, name: &str) -> Option<&'a str> {
    h.get(name).and_then(|v| v.to_str().ok())
}

fn denied(d: Denied) -> Response {
    let status = StatusCode::from_u16(d.status).unwrap_or(StatusCode::FORBIDDEN);
    (status, Json(Reply::refused(d.reason))).into_response()
}

async fn config(State(p): State<Panel>) -> Json<Value> {
    Json(json!({
        "token_required": p.access.token_required(),
        "controller_node": format!("/{}", p.controller),
        "plant_node": format!("/{}", p.plant),
        "limits": {
            "max_top_drive_speed": p.limits.max_top_drive_speed,
            "max_weight_on_bit": p.limits.max_weight_on_bit,
            "brake_max_force": p.brake_max_force,
        },
        "modes": drill_core::control::ControllerMode::NAMES,
        "history_s": p.history,
    }))
}

async fn command(State(p): State<Panel>, headers: HeaderMap, body: String) -> Response {
    if let Err(d) = p.access.check(
        header(&headers, "x-drill-token"),
        header(&headers, "origin"),
        header(&headers, "host"),
    ) {
        return denied(d);
    }
    let body: Value = match serde_json::from_str(&body) {
        Ok(v) => v,
        Err(e) => {
            return Json(Reply::refused(format!("the command is not JSON: {e}"))).into_response()
        }
    };
    let c = match parse(&body, &p.limits) {
        Ok(c) => c,
        Err(e) => return Json(Reply::refused(e)).into_response(),
    };
    let (tx, rx) = tokio::sync::oneshot::channel();
    let job = Job {
        op: Op::Command(c),
        reply: Box::new(move |o| {
            let _ = tx.send(o);
        }),
    };
    let sent = p.jobs.lock().map(|j| j.send(job).is_ok()).unwrap_or(false);
    let reply = match (sent, rx.await) {
        (true, Ok(Outcome::Reply(r))) => r,
        (true, Ok(_)) => Reply::refused("unexpected answer from the graph"),
        _ => Reply::refused("the graph is not running"),
    };
    Json(reply).into_response()
}

async fn live(
    State(p): State<Panel>,
    headers: HeaderMap,
    Query(q): Query<HashMap<String, String>>,
    ws: WebSocketUpgrade,
) -> Response {
    if let Err(d) = p.access.check(
        q.get("token").map(String::as_str),
        header(&headers, "origin"),
        header(&headers, "host"),
    ) {
        return denied(d);
    }
    ws.on_upgrade(move |socket| stream(socket, p))
}

/// Pushes what is new to one client every period, and the status once a second.
async fn stream(mut socket: WebSocket, p: Panel) {
    let mut cursor = Cursor::default();
    let mut tick = tokio::time::interval(p.period);
    let per_status = (1.0 / p.period.as_secs_f64()).ceil().max(1.0) as u64;
    let mut n = 0u64;
    loop {
        tick.tick().await;
        let frames = {
            let live = p.live.lock().unwrap_or_else(|e| e.into_inner());
            let (frames, next) = live.frames_since(cursor, n.is_multiple_of(per_status));
            cursor = next;
            frames
        };
        n += 1;
        for f in frames {
            if socket
                .send(Message::Text(f.to_string().into()))
                .await
                .is_err()
            {
                return;
            }
        }
    }
}

/// Serves until the process ends.
pub async fn serve(listener: tokio::net::TcpListener, panel: Panel, web_root: PathBuf) {
    let files =
        tower_http::services::ServeDir::new(&web_root).append_index_html_on_directories(true);
    let app = Router::new()
        .route("/api/config", get(config))
        .route("/api/command", post(command))
        .route("/api/live", get(live))
        .fallback_service(files)
        .with_state(panel);
    if let Err(e) = axum::serve(listener, app).await {
        eprintln!("drill_bridge: panel server stopped: {e}");
    }
}
