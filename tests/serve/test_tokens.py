"""Participant links: 256 random bits, stored only as their SHA-256, the newest link per participant."""

from __future__ import annotations

import base64
import hashlib

from coadapt_study.serve.tokens import TOKEN_BYTES, AdminToken, TokenStore


def test_a_link_token_has_at_least_128_bits_and_only_its_hash_is_stored(tmp_path) -> None:
    store = TokenStore(tmp_path)
    token = store.invite("P21")
    assert len(base64.urlsafe_b64decode(token + "=")) == TOKEN_BYTES >= 16
    text = store.path.read_text()
    assert token not in text and hashlib.sha256(token.encode()).hexdigest() in text
    assert store.participant_of(token) == "P21"


def test_tokens_differ_and_open_only_their_own_participant(tmp_path) -> None:
    store = TokenStore(tmp_path)
    a, b = store.invite("P21"), store.invite("P22")
    assert a != b
    assert (store.participant_of(a), store.participant_of(b)) == ("P21", "P22")
    assert store.participant_of(a[:-1] + ("A" if a[-1] != "A" else "B")) is None
    assert store.participant_of("../../etc/passwd") is None and store.participant_of("") is None


def test_a_new_invitation_retires_the_old_link(tmp_path) -> None:
    store = TokenStore(tmp_path)
    old = store.invite("P21")
    new = store.invite("P21")
    assert store.participant_of(old) is None and store.participant_of(new) == "P21"


def test_the_admin_token_accepts_itself_only() -> None:
    admin = AdminToken()
    assert admin.accepts(admin.token)
    assert not admin.accepts(None) and not admin.accepts("") and not admin.accepts(admin.token + "x")
