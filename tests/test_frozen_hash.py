"""A frozen object that keys caches keeps its hash, and leaves it out when pickled."""

import copy
import dataclasses
import pickle

from helpers import problem
from recopt.util.frozen import hash_once, state_without_hash


@dataclasses.dataclass(frozen=True)
class _Point:
    x: float
    y: str

    def __hash__(self):
        return hash_once(self, lambda p: (p.x, p.y))

    __getstate__ = state_without_hash


def test_the_hash_is_that_of_the_key_and_computed_once():
    calls = []
    p = _Point(1.5, "a")
    key = (1.5, "a")

    def counted(obj):
        calls.append(obj)
        return key

    assert hash_once(p, counted) == hash(key)
    assert hash_once(p, counted) == hash(key)
    assert len(calls) == 1


def test_a_pickled_or_copied_object_hashes_anew_and_equal():
    p = _Point(2.0, "b")
    h = hash(p)
    assert "_hash" in p.__dict__
    for twin in (pickle.loads(pickle.dumps(p)), copy.deepcopy(p), copy.copy(p)):
        assert "_hash" not in twin.__dict__
        assert twin == p and hash(twin) == h


def test_a_problem_hashes_as_its_compared_fields_and_pickles_without_its_hash():
    p = problem("rpv_class1")
    compared = tuple(getattr(p, f.name) for f in dataclasses.fields(p) if f.compare)
    assert hash(p) == hash(compared)
    twin = pickle.loads(pickle.dumps(p))
    assert "_hash" not in twin.__dict__
    assert twin == p and hash(twin) == hash(p)
    assert {p: 1}[twin] == 1


def test_a_problem_changed_by_with_values_hashes_its_own_fields():
    p = problem("rpv_class1")
    hash(p)
    heavier = p.with_values(weight=2.0 * p.weight)
    assert "_hash" not in heavier.__dict__
    assert hash(heavier) == hash(problem("rpv_class1").with_values(weight=2.0 * p.weight))
    assert heavier != p
