"""ProtocolSource: a file and its overrides as one picklable value with the resulting protocol's hash."""

from __future__ import annotations

import hashlib
import pickle

from coadapt_study.protocol.loader import default_protocol_path, protocol_hash
from coadapt_study.protocol.overrides import parse_override
from coadapt_study.protocol.source import ProtocolSource


def test_without_overrides_the_hash_is_the_files() -> None:
    source = ProtocolSource.of(None)
    assert source.path == default_protocol_path()
    assert source.sha256() == protocol_hash(default_protocol_path())
    assert source.sha256() == hashlib.sha256(default_protocol_path().read_bytes()).hexdigest()


def test_overrides_change_the_hash_whatever_their_order() -> None:
    plain = ProtocolSource.of(None).sha256()
    a = ProtocolSource.of(None, ["tasks.task1.reference_force_n=60", "learning.ppo.log_std_init=0"])
    b = ProtocolSource.of(None, ["learning.ppo.log_std_init=0", "tasks.task1.reference_force_n=60"])
    c = ProtocolSource.of(None, ["tasks.task1.reference_force_n=61", "learning.ppo.log_std_init=0"])
    assert a.sha256() == b.sha256() != plain
    assert c.sha256() not in (plain, a.sha256())
    assert a.override_texts == ["learning.ppo.log_std_init=0", "tasks.task1.reference_force_n=60"]
    assert a.describe().endswith("--set learning.ppo.log_std_init=0 --set tasks.task1.reference_force_n=60")


def test_a_source_travels_to_a_worker_and_loads_the_same_protocol() -> None:
    source = ProtocolSource.of(None, ["tasks.task2.reference_force_n=55"])
    copy = pickle.loads(pickle.dumps(source))
    assert copy == source
    assert copy.load() == source.load()
    assert copy.load().tasks.task2.reference_force_n == 55.0


def test_an_override_given_by_grid_is_the_same_override_named_by_its_option() -> None:
    by_set = ProtocolSource.of(None, ["learning.ppo.log_std_init=0"])
    by_grid = ProtocolSource.of(None, [parse_override("learning.ppo.log_std_init=0", "--grid")])
    assert by_grid == by_set and by_grid.sha256() == by_set.sha256()  # a sweep's cell resumes a --set run
    assert by_grid.describe().endswith(" --grid learning.ppo.log_std_init=0")
    assert pickle.loads(pickle.dumps(by_grid)).overrides[0].option == "--grid"
