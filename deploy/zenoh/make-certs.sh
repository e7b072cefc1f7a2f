#!/bin/sh
# Make a private CA and a server certificate for the plumeforge Zenoh router (TLS).
#
#   deploy/zenoh/make-certs.sh OUT_DIR NAME [NAME ...]
#
# NAME: every DNS name or IP address clients will use to reach the router
# (the certificate's subjectAltName; rustls, which Zenoh uses, ignores the
# CN). Writes OUT_DIR/ca.pem (give it to every client as
# root_ca_certificate), OUT_DIR/ca-key.pem (keep it offline), and
# OUT_DIR/router.pem + OUT_DIR/router-key.pem (the router's
# listen_certificate and listen_private_key). Needs openssl >= 1.1.1.
set -eu

if [ "$#" -lt 2 ]; then
    echo "usage: $0 OUT_DIR NAME [NAME ...]   (NAME: router DNS name or IP)" >&2
    exit 2
fi
out=$1
shift
days=${DAYS:-825}
mkdir -p "$out"
umask 077

san=""
for name in "$@"; do
    case $name in
        *[!0-9.]*) entry="DNS:$name" ;;  # anything but digits and dots: a host name
        *) entry="IP:$name" ;;
    esac
    san="${san:+$san,}$entry"
done

# The CA: a self-signed certificate that may only sign (basicConstraints CA:TRUE).
openssl req -x509 -newkey rsa:3072 -nodes -sha256 -days "$days" \
    -subj "/CN=plumeforge zenoh CA" \
    -addext "basicConstraints=critical,CA:TRUE" \
    -addext "keyUsage=critical,keyCertSign,cRLSign" \
    -keyout "$out/ca-key.pem" -out "$out/ca.pem" 2>/dev/null

# The router: a key, a request, and a certificate signed by the CA for the given names.
openssl req -newkey rsa:3072 -nodes -sha256 -subj "/CN=$1" \
    -keyout "$out/router-key.pem" -out "$out/router.csr" 2>/dev/null
ext="$out/router.ext"
cat > "$ext" <<EXT
basicConstraints=critical,CA:FALSE
keyUsage=critical,digitalSignature,keyEncipherment
extendedKeyUsage=serverAuth
subjectAltName=$san
EXT
openssl x509 -req -in "$out/router.csr" -CA "$out/ca.pem" -CAkey "$out/ca-key.pem" \
    -CAcreateserial -sha256 -days "$days" -extfile "$ext" -out "$out/router.pem" 2>/dev/null
rm -f "$out/router.csr" "$ext" "$out/ca.srl"
chmod 644 "$out/ca.pem" "$out/router.pem"
echo "wrote $out/ca.pem $out/router.pem $out/router-key.pem ($san)" >&2
