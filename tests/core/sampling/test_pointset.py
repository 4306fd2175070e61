"""The shipped relaxed progressive point table: integrity, prefix regeneration, spread vs Halton."""
import importlib.util
import json
import os

import numpy as np
import pytest

from conftest import ROOT
from vem_eval import pointset_measures
from vem_lights.core.sampling import halton, pointset


def _script():
    spec = importlib.util.spec_from_file_location("make_pointset", os.path.join(ROOT, "scripts", "make_pointset.py"))
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_table_loads_verified_and_in_range():
    doc = pointset.load()
    pts = doc["points"]
    assert pts.shape[0] >= 4096 and pts.shape[1] == 2
    assert np.all(pts >= 0) and np.all(pts < 1)
    assert doc["version"] >= 1 and doc["sha256"] == pointset.points_checksum(pts)
    assert not pts.flags.writeable
    assert len(np.unique(pts, axis=0)) == len(pts)


def test_prefix_property_and_first_points():
    pts = pointset.load()["points"]
    for n in (0, 1, 7, 64, 1000, len(pts)):
        np.testing.assert_array_equal(pointset.first_points(n), pts[:n])
    with pytest.raises(pointset.PointSetError, match="holds"):
        pointset.first_points(len(pts) + 1)
    with pytest.raises(ValueError):
        pointset.first_points(-1)


def test_regenerating_a_prefix_reproduces_the_table():
    mp = _script()
    doc = pointset.load()
    assert doc["parameters"] == mp.PARAMS
    p = mp.relax(**dict(mp.PARAMS, count=384))      # point k depends on 0 … k−1 and a look-ahead only
    np.testing.assert_allclose(p, doc["points"][:384], rtol=0, atol=1e-12)


def test_each_point_stays_near_its_halton_position():
    pts = pointset.load()["points"]
    raw = halton.halton_2d(len(pts))
    d = np.abs(pts - raw)
    d = np.minimum(d, 1 - d)
    limit = _script().PARAMS["radius"] * pointset_measures.hex_spacing(np.arange(1, len(pts) + 1))
    assert np.all(np.hypot(d[:, 0], d[:, 1]) <= limit * (1 + 1e-9))


@pytest.mark.parametrize("n", [64, 256, 1024, 4096])
def test_spread_better_than_raw_halton(n):
    relaxed = pointset_measures.spread(pointset.first_points(n))
    raw = pointset_measures.spread(halton.halton_2d(n))
    assert relaxed["min_distance"] > 1.3 * raw["min_distance"]
    assert relaxed["mean_nn"] > raw["mean_nn"]


def test_spread_measures_on_known_sets():
    g = (np.stack(np.meshgrid(np.arange(8), np.arange(8)), -1).reshape(-1, 2) + 0.5) / 8
    nn = pointset_measures.nearest_neighbour_distances(g)
    np.testing.assert_allclose(nn, 1 / 8)
    assert pointset_measures.nearest_neighbour_distances(np.array([[0.01, 0.5], [0.99, 0.5]]), toroidal=True)[0] == pytest.approx(0.02)
    # Warnock for one point at the origin: T² = 1/9 − 1/2 + 1
    assert pointset_measures.l2_star_discrepancy(np.array([[0.0, 0.0]])) == pytest.approx(np.sqrt(1 / 9 - 1 / 2 + 1))
    rng = np.random.default_rng(0)
    assert pointset_measures.l2_star_discrepancy(halton.halton_2d(256)) < pointset_measures.l2_star_discrepancy(rng.random((256, 2)))


def test_missing_or_corrupt_table_is_a_clear_error(tmp_path):
    with pytest.raises(pointset.PointSetError, match="missing"):
        pointset.load(path=str(tmp_path / "none.json"))
    bad = tmp_path / "bad.json"
    bad.write_text("{not json")
    with pytest.raises(pointset.PointSetError, match="cannot be read"):
        pointset.load(path=str(bad))
    doc = json.load(open(pointset.table_path()))
    doc["points"][10][0] += 1e-9
    tampered = tmp_path / "tampered.json"
    tampered.write_text(json.dumps(doc))
    with pytest.raises(pointset.PointSetError, match="corrupt"):
        pointset.load(path=str(tampered))
    doc["points"][10][0] = 1.5
    tampered.write_text(json.dumps(doc))
    with pytest.raises(pointset.PointSetError, match="outside"):
        pointset.load(path=str(tampered))
    del doc["sha256"]
    tampered.write_text(json.dumps(doc))
    with pytest.raises(pointset.PointSetError, match="sha256"):
        pointset.load(path=str(tampered))
