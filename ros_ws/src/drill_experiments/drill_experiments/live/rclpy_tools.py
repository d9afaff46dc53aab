"""Small rclpy helpers for scripts that drive the drill nodes.

`call` is the product's fix for a first-call race of RustDDS services (ros2-stack pitfall 4): a
request that reaches a fresh server before the server has matched the client's writer is
dropped, and Fast DDS would only resend it on its next heartbeat (about 3 s later). `call`
resends after a short wait instead, so every script gets an answer promptly and never hangs.
"""

from __future__ import annotations

import time
from typing import Callable

import rclpy
from rclpy.executors import SingleThreadedExecutor

_executors: dict = {}


def executor_for(node):
    """The executor that spins `node`: rclpy's global one for a node of the default context, or
    one of the node's own context (a DDS participant of its own), kept while that context is
    up."""
    ctx = node.context
    if ctx is rclpy.get_default_context():
        return None
    for c in [c for c in _executors if not c.ok()]:
        _executors.pop(c).shutdown()
    if ctx not in _executors:
        _executors[ctx] = SingleThreadedExecutor(context=ctx)
    return _executors[ctx]


def spin_until(node, cond: Callable[[], bool], timeout: float) -> bool:
    """Spins `node` until `cond()` holds or `timeout` wall seconds pass; returns `cond()`."""
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        rclpy.spin_once(node, executor=executor_for(node), timeout_sec=0.02)
        if cond():
            return True
    return cond()


def call(node, client, request, timeout: float = 10.0, resend_after: float = 0.5):
    """Calls a service and returns its response, resending the request every `resend_after`
    seconds until one is answered; raises TimeoutError after `timeout` seconds."""
    if not client.wait_for_service(timeout_sec=timeout):
        raise TimeoutError(f"{client.srv_name}: no such service within {timeout} s")
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        fut = client.call_async(request)
        rclpy.spin_until_future_complete(node, fut, executor=executor_for(node), timeout_sec=resend_after)
        if fut.done():
            return fut.result()
        client.remove_pending_request(fut)
    raise TimeoutError(f"{client.srv_name}: no answer within {timeout} s")
