"""Desk blocks held out inside the desk rotations' training sides, and the scene term."""

from __future__ import annotations

import pytest

from rgbd_rbf.evaluation import desk_validation_pairs, with_scene_term

BLOCKS = [list(range(1, 34, 2)), list(range(35, 66, 2)), list(range(67, 98, 2))]


def test_every_other_block_is_held_out_once_per_rotation():
    pairs = desk_validation_pairs(BLOCKS, gap=5)
    assert len(pairs) == 6
    assert {(p.outer, p.inner) for p in pairs} == {
        (f"desk:block{b}", f"desk:block{c}") for b in (1, 2, 3) for c in (1, 2, 3) if b != c
    }


@pytest.mark.parametrize("pair", desk_validation_pairs(BLOCKS, gap=5), ids=lambda p: p.name)
def test_no_frame_near_either_block_trains(pair):
    outer = BLOCKS[int(pair.outer[-1]) - 1]
    near = {n + d for n in [*outer, *pair.frames] for d in range(-5, 6)}
    assert not any(pair.trains(n) for n in near)
    assert all(pair.trains(n) for n in range(-20, 120) if n not in near)
    assert pair.trains(None)  # rows of no desk frame always train


def test_the_worst_block_decides_the_scene_term():
    row = with_scene_term({"score_D": 0.2}, [
        {"found_share": 0.95, "false_per_frame": 0.4},
        {"found_share": 0.85, "false_per_frame": 0.9},
        {"found_share": None, "false_per_frame": 0.0},
    ])  # fmt: skip
    assert row["scene_term"] == pytest.approx([0.0, 0.45, 0.9])
    assert row["score_E"] == pytest.approx(1.1)
