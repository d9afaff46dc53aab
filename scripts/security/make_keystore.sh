#!/usr/bin/env bash
# make_keystore.sh DIR: an sros2-style DDS Security keystore for the drill graph, with openssl only
# (sros2 is not on PyPI). README "Running with DDS Security" says how the nodes use it.
#
#   DIR/public/{identity,permissions}_ca.cert.pem    the two CAs' certificates
#   DIR/private/{identity,permissions}_ca.key.pem    their keys (keep them off the robot)
#   DIR/enclaves/governance.{xml,p7s}                the domain's rules, signed by the permissions CA
#   DIR/enclaves/drill/<node>/                       one enclave per node: cert.pem, key.pem,
#       permissions.{xml,p7s} and links to the CA certificates and governance.p7s (sros2's names,
#       which RustDDS's DomainParticipantSecurityConfigFiles::with_ros_default_names reads)
#
# Enclaves: /drill/plant, /drill/controller, /drill/spectrum, /drill/bag (record only),
# /drill/operator (the one that commands: setpoints, WOB, brake, trip reset, parameters) and
# /drill/monitor (sees every drill topic, commands nothing).
#
# Rerunning on an existing DIR keeps its CAs and enclave keys (so deployed enclaves stay valid),
# adds what is missing and rewrites and re-signs the XML. The XML is byte-for-byte the same on
# every run; keys, certificate dates and the ECDSA signatures (openssl 3.0 signs with a random
# nonce) are not.
set -euo pipefail

if [ $# -ne 1 ] || [ "${1#-}" != "$1" ]; then
  echo "usage: $0 DIR" >&2
  exit 2
fi
command -v openssl >/dev/null || { echo "$0: openssl is missing (apt-get install openssl)" >&2; exit 1; }
ks=$1
mkdir -p "$ks/public" "$ks/private" "$ks/enclaves"
ks=$(cd "$ks" && pwd)
umask 077  # keys; the certificates and documents are made readable below

# Every domain id a drill graph may use (232 is the largest rmw allows).
DOMAINS='<id_range><min>0</min><max>232</max></id_range>'
DAYS=3650

# digitalSignature too: the permissions CA signs the XML documents itself (S/MIME).
ca() {  # ca NAME: a self-signed P-256 CA, made once
  local name=$1
  [ -f "$ks/private/${name}.key.pem" ] && [ -f "$ks/public/${name}.cert.pem" ] && return
  openssl req -x509 -new -newkey ec -pkeyopt ec_paramgen_curve:prime256v1 -nodes -sha256 \
    -days "$DAYS" -subj "/CN=drill ${name//_/ }" -set_serial 1 \
    -addext basicConstraints=critical,CA:TRUE -addext keyUsage=critical,keyCertSign,cRLSign,digitalSignature \
    -keyout "$ks/private/${name}.key.pem" -out "$ks/public/${name}.cert.pem" 2>/dev/null
  chmod 644 "$ks/public/${name}.cert.pem"
}

sign() {  # sign IN.xml OUT.p7s: S/MIME signature by the permissions CA, as DDS Security wants
  openssl smime -sign -text -in "$1" -out "$2" \
    -signer "$ks/public/permissions_ca.cert.pem" -inkey "$ks/private/permissions_ca.key.pem"
  chmod 644 "$2"
}

ca identity_ca
ca permissions_ca

# Governance: no unauthenticated participant joins, every participant needs valid permissions,
# RTPS messages, discovery and liveliness are encrypted, and every topic is under read and
# write access control with its submessages encrypted (metadata ENCRYPT). data_protection_kind
# stays NONE: with SIGN or ENCRYPT RustDDS 0.15.1 delivers nothing (measured); metadata ENCRYPT
# already encrypts the whole DATA submessage, payload included.
cat > "$ks/enclaves/governance.xml" <<EOF
<?xml version="1.0" encoding="UTF-8"?>
<dds xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance"
     xsi:noNamespaceSchemaLocation="http://www.omg.org/spec/DDS-SECURITY/20170901/omg_shared_ca_governance.xsd">
  <domain_access_rules>
    <domain_rule>
      <domains>$DOMAINS</domains>
      <allow_unauthenticated_participants>false</allow_unauthenticated_participants>
      <enable_join_access_control>true</enable_join_access_control>
      <discovery_protection_kind>ENCRYPT</discovery_protection_kind>
      <liveliness_protection_kind>ENCRYPT</liveliness_protection_kind>
      <rtps_protection_kind>ENCRYPT</rtps_protection_kind>
      <topic_access_rules>
        <topic_rule>
          <topic_expression>*</topic_expression>
          <enable_discovery_protection>true</enable_discovery_protection>
          <enable_liveliness_protection>true</enable_liveliness_protection>
          <enable_read_access_control>true</enable_read_access_control>
          <enable_write_access_control>true</enable_write_access_control>
          <metadata_protection_kind>ENCRYPT</metadata_protection_kind>
          <data_protection_kind>NONE</data_protection_kind>
        </topic_rule>
      </topic_access_rules>
    </domain_rule>
  </domain_access_rules>
</dds>
EOF
chmod 644 "$ks/enclaves/governance.xml"
sign "$ks/enclaves/governance.xml" "$ks/enclaves/governance.p7s"

# DDS names of the graph (ROS 2 mangling: rt/ topics, rq/<srv>Request and rr/<srv>Reply), from
# the graph's one table, drill_ros/topics.yaml: PUB_x and SUB_x are the topics the table says
# x publishes and subscribes, SERVES_x and CALLS_x its services, ALL_TOPICS every topic.
table="$(cd "$(dirname "$0")/../.." && pwd)/drill_ros/topics.yaml"
py="$(cd "$(dirname "$0")/../.." && pwd)/.venv/bin/python"
[ -x "$py" ] || py=python3
eval "$("$py" - "$table" <<'PY'
import sys
import yaml

table = yaml.safe_load(open(sys.argv[1]))
topics, services = table["topics"], table["services"]


def emit(var, names):
    print(f'{var}="{" ".join(names)}"')


emit("ALL_TOPICS", ["rt" + t["name"] for t in topics])
for who in ("drill_plant", "drill_controller", "drill_spectrum", "operator"):
    emit(f"PUB_{who}", ["rt" + t["name"] for t in topics if who in t["publishers"]])
    emit(f"SUB_{who}", ["rt" + t["name"] for t in topics if who in t["subscribers"]])
    emit(f"SERVES_{who}", [s["name"][1:] for s in services if s["server"] == who])
    emit(f"CALLS_{who}", [s["name"][1:] for s in services if who in s["clients"]])
PY
)"
NODES="drill_plant drill_controller drill_spectrum drill_bag"
# What every ROS node's context and node open: the graph's discovery info, parameter events,
# and rosout (written by all; read by the bag and the observers).
HOUSEKEEPING="ros_discovery_info rt/parameter_events"
# ros2-client's spinner reads /clock in every node (for use_sim_time).
HOUSEKEEPING_SUB="rt/clock"

topics() { local t; for t in "$@"; do printf '          <topic>%s</topic>\n' "$t"; done; }
requests() { local s; for s in "$@"; do printf 'rq/%sRequest ' "$s"; done; }
replies() { local s; for s in "$@"; do printf 'rr/%sReply ' "$s"; done; }
# A node serves its own parameter services (drill_nodes/src/ros/param_server.rs): rq/<node>/...
params_served() { printf 'rq/%s/*Request ' "$1"; }
params_replied() { printf 'rr/%s/*Reply ' "$1"; }

# shellcheck disable=SC2086  # the lists are meant to split into words
role() {  # role ENCLAVE: "PUBLISH|SUBSCRIBE" topic lists of the enclave
  local n
  case $1 in
    /drill/plant | /drill/controller | /drill/spectrum)
      n=drill_${1#/drill/}
      local pub=PUB_$n sub=SUB_$n serves=SERVES_$n
      echo "${!pub} $(replies ${!serves}) $(params_replied $n) rt/rosout|${!sub} $(requests ${!serves}) $(params_served $n)" ;;
    /drill/bag)
      echo "$(params_replied drill_bag) rt/rosout|$ALL_TOPICS rt/rosout $(params_served drill_bag)" ;;
    /drill/operator)
      local rq="" rr=""
      for n in $NODES; do rq+="rq/$n/*Request "; rr+="rr/$n/*Reply "; done
      echo "$PUB_operator $(requests $CALLS_operator) $rq rt/rosout|$ALL_TOPICS $(replies $CALLS_operator) $rr rt/rosout" ;;
    /drill/monitor)
      echo "rt/rosout|$ALL_TOPICS rt/rosout" ;;
  esac
}

permissions_xml() {  # permissions_xml ENCLAVE
  local lists pub sub
  lists=$(role "$1")
  pub=${lists%%|*}
  sub=${lists#*|}
  # shellcheck disable=SC2086
  cat <<EOF
<?xml version="1.0" encoding="UTF-8"?>
<dds xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance"
     xsi:noNamespaceSchemaLocation="http://www.omg.org/spec/DDS-Security/20170901/omg_shared_ca_permissions.xsd">
  <permissions>
    <grant name="$1">
      <subject_name>CN=$1</subject_name>
      <validity>
        <not_before>2025-01-01T00:00:00</not_before>
        <not_after>2099-12-31T23:59:59</not_after>
      </validity>
      <allow_rule>
        <domains>$DOMAINS</domains>
        <publish>
          <topics>
$(topics $HOUSEKEEPING $pub)
          </topics>
        </publish>
        <subscribe>
          <topics>
$(topics $HOUSEKEEPING $HOUSEKEEPING_SUB $sub)
          </topics>
        </subscribe>
      </allow_rule>
      <default>DENY</default>
    </grant>
  </permissions>
</dds>
EOF
}

link() {  # link TARGET LINKNAME: a relative link, so the keystore can move
  ln -sfn "$(realpath --relative-to="$(dirname "$2")" "$1")" "$2"
}

enclave() {  # enclave NAME: key and certificate (made once), permissions (always)
  local name=$1 dir="$ks/enclaves${1}"
  mkdir -p "$dir"
  if [ ! -f "$dir/key.pem" ] || [ ! -f "$dir/cert.pem" ]; then
    # The subject is the enclave's name, as sros2 writes it; the permissions grant matches it.
    openssl req -new -newkey ec -pkeyopt ec_paramgen_curve:prime256v1 -nodes -sha256 \
      -subj "/CN=${name//\//\\/}" -keyout "$dir/key.pem" -out "$dir/req.csr" 2>/dev/null
    openssl x509 -req -in "$dir/req.csr" -days "$DAYS" -sha256 \
      -CA "$ks/public/identity_ca.cert.pem" -CAkey "$ks/private/identity_ca.key.pem" \
      -set_serial "0x$(printf '%s' "$name" | sha256sum | cut -c1-16)" \
      -extfile <(printf 'basicConstraints=critical,CA:FALSE\nkeyUsage=critical,digitalSignature,keyAgreement\n') \
      -out "$dir/cert.pem" 2>/dev/null
    rm -f "$dir/req.csr"
    chmod 644 "$dir/cert.pem"
  fi
  permissions_xml "$name" > "$dir/permissions.xml"
  chmod 644 "$dir/permissions.xml"
  sign "$dir/permissions.xml" "$dir/permissions.p7s"
  link "$ks/public/identity_ca.cert.pem" "$dir/identity_ca.cert.pem"
  link "$ks/public/permissions_ca.cert.pem" "$dir/permissions_ca.cert.pem"
  link "$ks/enclaves/governance.p7s" "$dir/governance.p7s"
}

for e in /drill/plant /drill/controller /drill/spectrum /drill/bag /drill/operator /drill/monitor; do
  enclave "$e"
done
chmod 755 "$ks" "$ks/public" "$ks/enclaves"
echo "keystore $ks: enclaves $(cd "$ks/enclaves" && find . -name cert.pem -printf '%h\n' | sort | sed 's|^\.||' | tr '\n' ' ')"
