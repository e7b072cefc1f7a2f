"""Campaign configs: cells are the cross product of the factors, trials are paired by seed,
and every mistake is named before anything runs."""

from __future__ import annotations

from pathlib import Path

import pytest

from common.campaign import load_any_campaign, load_campaign, parse_campaign
from common.config import ConfigError, load_experiment


def _campaign(**fields: object) -> dict[str, object]:
    return {"name": "c", "base": "quick", "factors": {"algorithm": ["g1", "sgp"]}, **fields}


def test_cells_cross_the_factors_in_order_and_trials_share_seeds() -> None:
    campaign = parse_campaign(_campaign(
        factors={"algorithm": ["g1", "sgp", "gr"], "environment": ["stable", "meandering"]},
        set={"population": 50}, trials=4, first_seed=10))
    cells = campaign.cells()
    assert [c.labels for c in cells[:3]] == [
        {"algorithm": "g1", "environment": "stable"},
        {"algorithm": "g1", "environment": "meandering"},
        {"algorithm": "sgp", "environment": "stable"}]
    assert len(cells) == 6
    assert {c.experiment.population for c in cells} == {50}
    assert [c.experiment.environment for c in cells] == ["stable", "meandering"] * 3
    # trial s of every cell: seed first_seed + s (the same training instance and seeds)
    trials = [[c.trial(campaign, s) for c in cells] for s in range(4)]
    assert [{e.seed for e in row} for row in trials] == [{10}, {11}, {12}, {13}]
    assert len({e.name for row in trials for e in row}) == 24
    quick = load_experiment("quick")
    assert cells[0].experiment.generations == quick.generations  # the rest is the base's


def test_named_overlays_fill_fields_from_the_cell() -> None:
    campaign = parse_campaign(_campaign(factors={
        "approach": {"G": {"method": "gp"},
                     "GPI": {"method": "gpi", "primitives": "osl",
                             "infotaxis": {"params_file": "ei_{environment}_{start}"}}},
        "environment": ["stable", "intermittent"], "start": ["corner"]}))
    gpi = [c for c in campaign.cells() if c.labels["approach"] == "GPI"]
    assert [c.experiment.infotaxis.params_file for c in gpi] == [
        "ei_stable_corner", "ei_intermittent_corner"]
    # the numbers come from each scenario's own file (thesis Table 4.15)
    assert gpi[0].experiment.infotaxis.df != gpi[1].experiment.infotaxis.df
    assert campaign.level_labels("approach") == ["G", "GPI"]


def test_a_comparison_may_take_some_levels_in_its_own_order() -> None:
    campaign = parse_campaign(_campaign(
        factors={"algorithm": ["g1", "sgp", "gr"]},
        compare=[{"factor": "algorithm", "levels": ["sgp", "g1"]}, {"factor": "algorithm"}]))
    assert [campaign.compared_levels(c) for c in campaign.compare] == [
        ["sgp", "g1"], ["g1", "sgp", "gr"]]


@pytest.mark.parametrize(("fields", "needle"), [
    ({"factors": {"colour": ["red"]}}, "factors.colour: a list of values must name an "
                                       "experiment field"),
    ({"factors": {"algorithm": ["g1", "g9"]}}, "algorithm = 'g9'"),
    ({"factors": {"algorithm": []}}, "factors.algorithm: give at least one level"),
    ({"factors": {"seed": [1, 2]}}, "name and seed are the campaign's"),
    ({"set": {"populaton": 5}}, "set.populaton: not an experiment field"),
    ({"trials": 0}, "trials = 0"),
    ({"compare": [{"factor": "environment"}]}, "compare.factor 'environment' is not a factor"),
    ({"factors": {"algorithm": ["g1"]}, "compare": [{"factor": "algorithm"}]},
     "compare.factor 'algorithm' has one level"),
    ({"compare": [{"factor": "algorithm", "metrics": ["speed"]}]}, "unknown metric 'speed'"),
    ({"compare": [{"factor": "algorithm", "levels": ["g1", "gx"]}]},
     "compare.levels 'gx': not a level of 'algorithm' (g1, sgp)"),
    ({"compare": [{"factor": "algorithm", "levels": ["g1", "g1"]}]},
     "compare.levels: give two or more distinct levels"),
    ({"factors": {"approach": {"X": {"infotaxis": {"params_file": "ei_{colour}"}}}}},
     "cannot fill"),
])
def test_mistakes_are_named(fields: dict[str, object], needle: str) -> None:
    with pytest.raises(ConfigError) as err:
        parse_campaign(_campaign(**fields))
    assert needle in str(err.value)


def test_bundled_smoke_campaign_is_small_and_paired(tmp_path: Path) -> None:
    smoke = load_campaign("smoke")
    cells = smoke.cells()
    assert len(cells) == 2 and smoke.trials == 5
    assert [c.labels["algorithm"] for c in cells] == ["g1", "sgp"]
    assert smoke.within(smoke.compare[0]) == ["environment", "start"]
    bad = tmp_path / "bad.yaml"
    bad.write_text("name: bad\nfactors: {algorithm: [g1]}\ntrials: -1\n")
    with pytest.raises(ConfigError, match=r"bad.yaml: trials = -1"):
        load_campaign(bad)


def test_every_bundled_campaign_loads_and_names_its_runs_uniquely() -> None:
    from common.config import configs_dir

    sizes = {}
    for path in sorted(configs_dir("campaigns").glob("*.yaml")):
        if path.stem.startswith("ch3"):  # a gp_benchmark campaign: no runs, no names
            bench = load_any_campaign(path.stem)
            sizes[path.stem] = len(bench.cells()) * bench.trials
            continue
        campaign = load_campaign(path.stem)
        cells = campaign.cells()
        evolved = [c for c in cells if c.source is None]
        names = {c.trial(campaign, s).name for c in evolved for s in range(campaign.trials)}
        assert len(names) == len(evolved) * campaign.trials, path.name
        sizes[path.stem] = len(names)
    # the thesis's chapter-4 and chapter-5 campaigns: 9 scenarios x approaches x 30 trials
    assert sizes["ch4_methods"] == 4 * 9 * 30 and sizes["ch4_evaluations"] == 4 * 9 * 30
    assert sizes["ch4_fitness"] == 6 * 9 * 30 and sizes["ch5_teams"] == 7 * 9 * 30
    assert sizes["ch3_benchmarks"] == 4 * 6 * 30  # 4 algorithms x 6 problems
    assert load_campaign("ch5_teams").level_labels("approach")[-3:] == [
        "G1to3", "G1to5", "G1to10"]


def test_transfer_cells_validate_a_source_cells_best_elsewhere() -> None:
    campaign = parse_campaign(_campaign(
        factors={"approach": {"G1": {"robots": 1}, "G3": {"robots": 3}},
                 "start": ["corner", "border"]},
        transfers={"approach": {"G1to3": {"from": "G1", "set": {"robots": 3}}}},
        compare=[{"factor": "approach"}]))
    cells = campaign.cells()
    assert campaign.level_labels("approach") == ["G1", "G3", "G1to3"]
    transfers = [c for c in cells if c.source is not None]
    assert [(c.index, c.source, c.labels["start"]) for c in transfers] == [
        (4, 0, "corner"), (5, 1, "border")]
    assert {c.experiment.robots for c in transfers} == {3}
    assert cells[transfers[0].source].labels == {"approach": "G1", "start": "corner"}


@pytest.mark.parametrize(("transfers", "needle"), [
    ({"colour": {"x": {"from": "g1"}}}, "transfers.colour: not a factor"),
    ({"algorithm": {"x": {"from": "g9"}}}, "transfers.algorithm.x.from 'g9': not an evolved"),
    ({"algorithm": {"sgp": {"from": "g1"}}}, "transfers.algorithm.sgp: already a level"),
    ({"algorithm": {"x": {"from": "g1", "set": {"robts": 3}}}},
     "transfers.algorithm.x.set.robts: not an experiment field"),
])
def test_transfer_mistakes_are_named(transfers: dict[str, object], needle: str) -> None:
    with pytest.raises(ConfigError) as err:
        parse_campaign(_campaign(transfers=transfers))
    assert needle in str(err.value)
