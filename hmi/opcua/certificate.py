"""The server's self-signed application certificate, created on first start."""

from __future__ import annotations

import os
import socket
from pathlib import Path

from cryptography.x509.oid import ExtendedKeyUsageOID

CERT_FILE = "server_cert.der"
KEY_FILE = "server_key.pem"


async def ensure_certificate(pki_dir: Path, app_uri: str) -> tuple[Path, Path]:
    """The certificate and key files in ``pki_dir``, made now when absent or unfit.

    A certificate is made anew when it is missing, expired, or names another
    application URI or host name (asyncua's own check, against this machine's name,
    which the certificate carries as its DNS name). The private key is kept mode 0600.

    Returns
    -------
    (cert_path, key_path)
    """
    from asyncua.crypto.cert_gen import setup_self_signed_certificate

    pki_dir.mkdir(parents=True, exist_ok=True)
    cert, key = pki_dir / CERT_FILE, pki_dir / KEY_FILE
    await setup_self_signed_certificate(
        key, cert, app_uri, socket.gethostname(), [ExtendedKeyUsageOID.SERVER_AUTH],
        {"countryName": "CH", "organizationName": "capsule-plc",
         "commonName": f"capsule-plc {app_uri.rsplit(':', 1)[-1]}"})
    os.chmod(key, 0o600)
    return cert, key
