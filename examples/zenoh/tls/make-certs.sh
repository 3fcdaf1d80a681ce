#!/bin/sh
# Make the private CA and the certificates of the TLS example (examples/zenoh/tls/*.json5) with openssl:
#   sh examples/zenoh/tls/make-certs.sh [DIR]      (default DIR: examples/zenoh/tls/certs)
# ca.pem + ca-key.pem (the CA), gcs.pem (server: SAN 127.0.0.1 and localhost), fc.pem and sim.pem (clients:
# CN fc / sim, the names the gcs's access-control list matches). Keys are written 0600 and never committed.
set -eu
dir=${1:-examples/zenoh/tls/certs}
days=${DAYS:-365}
mkdir -p "$dir"
umask 077
cd "$dir"
openssl req -x509 -newkey ec -pkeyopt ec_paramgen_curve:P-256 -nodes -days "$days" -subj "/CN=quadsitl example CA" \
  -addext "basicConstraints=critical,CA:TRUE" -addext "keyUsage=critical,keyCertSign,cRLSign" \
  -keyout ca-key.pem -out ca.pem 2>/dev/null
leaf() {  # leaf NAME EXTENDED-KEY-USAGE [SUBJECT-ALT-NAMES]
  openssl req -new -newkey ec -pkeyopt ec_paramgen_curve:P-256 -nodes -subj "/CN=$1" \
    -keyout "$1-key.pem" -out "$1.csr" 2>/dev/null
  {
    echo "basicConstraints=critical,CA:FALSE"
    echo "keyUsage=critical,digitalSignature,keyEncipherment"
    echo "extendedKeyUsage=$2"
    if [ -n "${3:-}" ]; then echo "subjectAltName=$3"; fi
  } > "$1.ext"
  openssl x509 -req -in "$1.csr" -CA ca.pem -CAkey ca-key.pem -CAcreateserial -days "$days" \
    -extfile "$1.ext" -out "$1.pem" 2>/dev/null
  rm -f "$1.csr" "$1.ext"
}
leaf gcs serverAuth,clientAuth "IP:127.0.0.1,DNS:localhost"
leaf fc clientAuth
leaf sim clientAuth
rm -f ca.srl
chmod 644 ./*.pem
chmod 600 ./*-key.pem
echo "wrote $(pwd): ca.pem gcs.pem fc.pem sim.pem and their keys"
