"""Throw-away fleet certificates for Zenoh mutual TLS, generated with `cryptography`.

A fleet is one certificate authority (CA) and one certificate per participant (``usv``,
``auv``, ``world``, ``gcs``, ...) whose subject common name (CN) is the participant's name:
Zenoh's access control matches a remote peer by that name (``access_control.subjects[].
cert_common_names``, Zenoh 1.x manual "Access Control"). Every certificate carries the
subject alternative names ``127.0.0.1`` and ``localhost`` so that
``transport.link.tls.verify_name_on_connect`` holds on loopback; for boats on a real network
pass their addresses in ``hosts``.

Nothing secret is committed: tests and `seatandem run --distributed` generate a fresh fleet in a
temporary directory. For a real deployment generate the CA once offline, keep its key off the
vehicles, and install only ``ca.pem`` and each vehicle's own ``<name>.pem``/``<name>-key.pem``.
"""

from __future__ import annotations

import datetime as _dt
import ipaddress
import os
from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path

from ..errors import ConfigError

__all__ = ["FleetCerts", "PeerCert", "make_fleet", "make_ca", "issue_cert"]


@dataclass(frozen=True)
class PeerCert:
    """Paths of one participant's certificate and private key (PEM)."""

    name: str
    certificate: Path
    private_key: Path


@dataclass(frozen=True)
class FleetCerts:
    """A fleet CA and the participants' certificates, all as PEM files in `directory`."""

    directory: Path
    ca_certificate: Path
    ca_key: Path
    peers: dict[str, PeerCert]

    def __getitem__(self, name: str) -> PeerCert:
        try:
            return self.peers[name]
        except KeyError:
            raise ConfigError(f"no fleet certificate for {name!r}; have {sorted(self.peers)}") from None


def _check_name(name: str) -> None:
    if not name or not all(c.isalnum() or c in "-_" for c in name):
        raise ConfigError(f"certificate name must be letters, digits, '-' or '_', got {name!r}")


def _write_private(path: Path, data: bytes) -> None:
    fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o600)
    with os.fdopen(fd, "wb") as f:
        f.write(data)


def _key():
    from cryptography.hazmat.primitives.asymmetric import ec

    return ec.generate_private_key(ec.SECP256R1())


def _key_pem(key) -> bytes:
    from cryptography.hazmat.primitives import serialization

    # PKCS#8, as rustls (Zenoh's TLS) reads it.
    return key.private_bytes(serialization.Encoding.PEM, serialization.PrivateFormat.PKCS8,
                             serialization.NoEncryption())


def make_ca(directory: str | os.PathLike, name: str = "seatandem-fleet-ca", days: float = 2.0):
    """Create a self-signed CA in `directory` (``ca.pem``, ``ca-key.pem``); returns (cert, key, paths)."""
    from cryptography import x509
    from cryptography.hazmat.primitives import hashes, serialization
    from cryptography.x509.oid import NameOID

    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    key = _key()
    subject = x509.Name([x509.NameAttribute(NameOID.COMMON_NAME, name)])
    now = _dt.datetime.now(_dt.timezone.utc)
    ski = x509.SubjectKeyIdentifier.from_public_key(key.public_key())
    cert = (
        x509.CertificateBuilder()
        .subject_name(subject)
        .issuer_name(subject)
        .public_key(key.public_key())
        .serial_number(x509.random_serial_number())
        .not_valid_before(now - _dt.timedelta(minutes=5))
        .not_valid_after(now + _dt.timedelta(days=days))
        .add_extension(x509.BasicConstraints(ca=True, path_length=0), critical=True)
        .add_extension(x509.KeyUsage(digital_signature=True, key_cert_sign=True, crl_sign=True,
                                     content_commitment=False, key_encipherment=False,
                                     data_encipherment=False, key_agreement=False,
                                     encipher_only=False, decipher_only=False), critical=True)
        .add_extension(ski, critical=False)
        .sign(key, hashes.SHA256())
    )
    ca_pem = directory / "ca.pem"
    ca_key = directory / "ca-key.pem"
    ca_pem.write_bytes(cert.public_bytes(serialization.Encoding.PEM))
    _write_private(ca_key, _key_pem(key))
    return cert, key, ca_pem, ca_key


def issue_cert(directory: str | os.PathLike, name: str, ca_cert, ca_key,
               hosts: Iterable[str] = ("127.0.0.1", "localhost"), days: float = 2.0) -> PeerCert:
    """Issue ``<name>.pem``/``<name>-key.pem`` signed by the CA, CN = `name`, SANs = `hosts`.

    The certificate is valid for both TLS server and client authentication, because every Zenoh
    peer both listens and connects.
    """
    from cryptography import x509
    from cryptography.hazmat.primitives import hashes, serialization
    from cryptography.x509.oid import ExtendedKeyUsageOID, NameOID

    _check_name(name)
    directory = Path(directory)
    key = _key()
    sans: list[x509.GeneralName] = []
    for h in hosts:
        try:
            sans.append(x509.IPAddress(ipaddress.ip_address(h)))
        except ValueError:
            sans.append(x509.DNSName(h))
    now = _dt.datetime.now(_dt.timezone.utc)
    cert = (
        x509.CertificateBuilder()
        .subject_name(x509.Name([x509.NameAttribute(NameOID.COMMON_NAME, name)]))
        .issuer_name(ca_cert.subject)
        .public_key(key.public_key())
        .serial_number(x509.random_serial_number())
        .not_valid_before(now - _dt.timedelta(minutes=5))
        .not_valid_after(now + _dt.timedelta(days=days))
        .add_extension(x509.BasicConstraints(ca=False, path_length=None), critical=True)
        .add_extension(x509.SubjectAlternativeName(sans), critical=False)
        .add_extension(x509.ExtendedKeyUsage([ExtendedKeyUsageOID.SERVER_AUTH,
                                              ExtendedKeyUsageOID.CLIENT_AUTH]), critical=False)
        .add_extension(x509.AuthorityKeyIdentifier.from_issuer_public_key(ca_key.public_key()),
                       critical=False)
        .sign(ca_key, hashes.SHA256())
    )
    cert_path = directory / f"{name}.pem"
    key_path = directory / f"{name}-key.pem"
    cert_path.write_bytes(cert.public_bytes(serialization.Encoding.PEM))
    _write_private(key_path, _key_pem(key))
    return PeerCert(name, cert_path, key_path)


def make_fleet(directory: str | os.PathLike, names: Iterable[str] = ("usv", "auv", "world", "gcs"),
               hosts: Iterable[str] = ("127.0.0.1", "localhost"), days: float = 2.0,
               ca_name: str = "seatandem-fleet-ca") -> FleetCerts:
    """A fresh fleet CA in `directory` and one certificate per name (CN = name)."""
    directory = Path(directory)
    ca_cert, ca_key, ca_pem, ca_key_path = make_ca(directory, ca_name, days)
    hosts = tuple(hosts)
    peers = {n: issue_cert(directory, n, ca_cert, ca_key, hosts, days) for n in names}
    return FleetCerts(directory, ca_pem, ca_key_path, peers)
