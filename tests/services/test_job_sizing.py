"""How a generation is cut into jobs (guided self-scheduling), in-process."""

from __future__ import annotations

import pytest

from services.coordinator import JobSizing


@pytest.mark.parametrize("processes", [1, 2, 4, 16])
@pytest.mark.parametrize("n", [1, 3, 10, 100, 500, 5000])
def test_sizes_cover_the_generation_within_bounds(processes: int, n: int) -> None:
    sizes = JobSizing(lambda: processes)(n)
    assert sum(sizes) == n
    assert all(1 <= s <= 64 for s in sizes)
    assert all(s >= 4 for s in sizes[:-1])  # only the remainder may be smaller
    assert sizes == sorted(sizes, reverse=True)  # big jobs first, small ones last


def test_two_processes_and_500_individuals() -> None:
    sizes = JobSizing(lambda: 2)(500)
    # each job takes a quarter of what is left, capped at 64, at least 4
    assert sizes[:6] == [64, 64, 64, 64, 61, 46]
    assert sizes[-3:] == [4, 4, 4]
    assert len(sizes) == 17  # 24 equal jobs of ~21 before


def test_no_live_worker_counts_as_one() -> None:
    assert JobSizing(lambda: 0)(100) == JobSizing(lambda: 1)(100)
