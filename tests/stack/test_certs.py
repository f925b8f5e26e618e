"""Throw-away fleet certificates (`seatandem.stack.certs`): names, chain, SANs, key files."""

from __future__ import annotations

import ipaddress
import stat

import pytest
from cryptography import x509
from cryptography.hazmat.primitives.asymmetric import ec
from cryptography.x509.oid import ExtendedKeyUsageOID, NameOID

from seatandem.errors import ConfigError
from seatandem.stack.certs import make_fleet


@pytest.fixture(scope="module")
def fleet(tmp_path_factory):
    return make_fleet(tmp_path_factory.mktemp("fleet"), ["usv", "auv", "gcs"])


def load(path):
    return x509.load_pem_x509_certificate(path.read_bytes())


def test_common_names_are_the_participants(fleet):
    for name in ("usv", "auv", "gcs"):
        cert = load(fleet[name].certificate)
        assert cert.subject.get_attributes_for_oid(NameOID.COMMON_NAME)[0].value == name


def test_signed_by_the_fleet_ca(fleet):
    ca = load(fleet.ca_certificate)
    assert ca.extensions.get_extension_for_class(x509.BasicConstraints).value.ca
    for name in ("usv", "auv"):
        cert = load(fleet[name].certificate)
        assert cert.issuer == ca.subject
        ca.public_key().verify(cert.signature, cert.tbs_certificate_bytes, ec.ECDSA(cert.signature_hash_algorithm))
        assert not cert.extensions.get_extension_for_class(x509.BasicConstraints).value.ca


def test_loopback_names_and_both_tls_roles(fleet):
    cert = load(fleet["usv"].certificate)
    san = cert.extensions.get_extension_for_class(x509.SubjectAlternativeName).value
    assert ipaddress.ip_address("127.0.0.1") in san.get_values_for_type(x509.IPAddress)
    assert "localhost" in san.get_values_for_type(x509.DNSName)
    eku = cert.extensions.get_extension_for_class(x509.ExtendedKeyUsage).value
    assert ExtendedKeyUsageOID.SERVER_AUTH in eku and ExtendedKeyUsageOID.CLIENT_AUTH in eku


def test_private_keys_are_owner_only_pkcs8(fleet):
    for p in (fleet.ca_key, fleet["auv"].private_key):
        assert stat.S_IMODE(p.stat().st_mode) == 0o600
        assert p.read_bytes().startswith(b"-----BEGIN PRIVATE KEY-----")


def test_two_fleets_differ_and_bad_names_are_refused(tmp_path, fleet):
    other = make_fleet(tmp_path / "other", ["auv"])
    assert load(other.ca_certificate).public_key().public_numbers() != \
        load(fleet.ca_certificate).public_key().public_numbers()
    with pytest.raises(ConfigError):
        make_fleet(tmp_path / "bad", ["a/b"])
    with pytest.raises(ConfigError):
        fleet["world"]
