"""CDPR geometry, kinematics (Eq. 12-16) and workspace."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from function_blocks.cdpr.geometry import CdprGeometry
from function_blocks.cdpr.kinematics import (
    forward_kinematics,
    forward_kinematics_closed_form,
    in_workspace,
    inverse_kinematics,
)
from function_blocks.cdpr.workspace import nearest_reachable


@pytest.fixture
def geom() -> CdprGeometry:
    return CdprGeometry.square_frame()


def _perturbed(geom: CdprGeometry, seed: int = 1, sigma_mm: float = 0.3) -> CdprGeometry:
    rng = np.random.default_rng(seed)
    return dataclasses.replace(
        geom, anchors_mm=geom.anchors_mm + rng.normal(0.0, sigma_mm, (4, 2))
    )


def _workspace_grid(geom: CdprGeometry, n: int = 41) -> np.ndarray:
    v = geom.workspace_vertices_mm
    xs = np.linspace(v[:, 0].min(), v[:, 0].max(), n)
    ys = np.linspace(v[:, 1].min(), v[:, 1].max(), n)
    pts = np.stack(np.meshgrid(xs, ys), axis=-1).reshape(-1, 2)
    return pts[[geom.contains(p) for p in pts]]


def test_square_frame_layout(geom: CdprGeometry) -> None:
    assert geom.anchors_mm.tolist() == [[-400, -400], [400, -400], [400, 400], [-400, 400]]
    assert np.allclose(np.abs(geom.attachments_mm), 18.5)
    # Corner order is cyclic, so Eq. 16 must pair the diagonals.
    assert geom.fk_pairs == ((0, 2), (1, 3))
    assert np.allclose(np.abs(geom.workspace_vertices_mm), 400 - 18.5 - 50)


def test_eq16_by_hand_numbers(geom: CdprGeometry) -> None:
    # S = (100, -50): C_i = +-381.5, squared lengths worked out by hand.
    lengths = np.sqrt([341734.5, 189134.5, 265434.5, 418034.5])
    # Pair (0,2): 2*763*(Sx+Sy) = 341734.5-265434.5 -> Sx+Sy = 50;
    # pair (1,3): 2*763*(Sy-Sx) = 189134.5-418034.5 -> Sy-Sx = -150.
    assert forward_kinematics_closed_form(geom, lengths) == pytest.approx([100.0, -50.0],
                                                                         abs=1e-9)
    assert inverse_kinematics(geom, [100.0, -50.0]) == pytest.approx(lengths, abs=1e-9)


def test_paper_pairing_is_singular_for_cyclic_order(geom: CdprGeometry) -> None:
    c = geom.cable_constants_mm
    m = np.array([c[1] - c[0], c[3] - c[2]])
    assert abs(np.linalg.det(m)) < 1e-9


def test_round_trip_whole_workspace_closed_form(geom: CdprGeometry) -> None:
    pts = _workspace_grid(geom)
    assert len(pts) > 1000
    lengths = inverse_kinematics(geom, pts)
    assert lengths.shape == (len(pts), 4)
    back = forward_kinematics_closed_form(geom, lengths)
    assert np.max(np.abs(back - pts)) < 1e-9


def test_round_trip_whole_workspace_refined_perturbed(geom: CdprGeometry) -> None:
    true = _perturbed(geom)
    pts = _workspace_grid(true, 21)
    lengths = inverse_kinematics(true, pts)
    back = forward_kinematics(true, lengths)
    assert np.max(np.abs(back - pts)) < 1e-9
    for p, row in zip(pts[::37], lengths[::37], strict=True):
        assert forward_kinematics(true, row) == pytest.approx(p, abs=1e-9)


def test_refinement_is_least_squares_for_inconsistent_lengths(geom: CdprGeometry) -> None:
    rng = np.random.default_rng(3)
    for _ in range(20):
        s = rng.uniform(-300, 300, 2)
        lengths = inverse_kinematics(geom, s) + rng.normal(0.0, 0.5, 4)
        closed = forward_kinematics_closed_form(geom, lengths)
        refined = forward_kinematics(geom, lengths)

        def cost(p: np.ndarray, lengths: np.ndarray = lengths) -> float:
            return float(np.sum((inverse_kinematics(geom, p) - lengths) ** 2))

        assert cost(refined) <= cost(closed) + 1e-12
        # Stationary: no small move lowers the cost.
        for d in ([1e-4, 0], [-1e-4, 0], [0, 1e-4], [0, -1e-4]):
            assert cost(refined) <= cost(refined + np.array(d)) + 1e-12


def test_counts_lengths_round_trip(geom: CdprGeometry) -> None:
    assert np.all(geom.lengths_to_counts(geom.home_lengths_mm) == 0.0)
    mm_per_count = 2 * math.pi * 20.0 / (10.0 * 4096.0)
    shorter = geom.home_lengths_mm - np.array([1.0, 0.0, -2.0, 0.0])
    assert geom.lengths_to_counts(shorter) == pytest.approx(
        np.array([1.0, 0.0, -2.0, 0.0]) / mm_per_count)
    counts = np.array([1234, -99999, 5, 0])
    assert geom.lengths_to_counts(geom.counts_to_lengths(counts)) == pytest.approx(counts)
    mirrored = dataclasses.replace(geom, winding_sign=-1.0)
    assert mirrored.lengths_to_counts(shorter) == pytest.approx(-geom.lengths_to_counts(shorter))


def test_counts_zero_is_home_off_centre() -> None:
    geom = CdprGeometry.square_frame(home_xy_mm=(50.0, -20.0))
    assert forward_kinematics(geom, geom.counts_to_lengths(np.zeros(4))) == pytest.approx(
        [50.0, -20.0], abs=1e-9)


def test_in_workspace(geom: CdprGeometry) -> None:
    assert in_workspace(geom, np.array([0.0, 0.0]))
    assert in_workspace(geom, np.array([331.5, 331.5]))
    assert not in_workspace(geom, np.array([331.6, 0.0]))
    assert not in_workspace(geom, np.array([math.nan, 0.0]))
    short = dataclasses.replace(geom, max_cable_length_mm=600.0)
    assert not in_workspace(short, np.array([-300.0, -300.0]))
    with pytest.raises(ValueError, match=r"expected shape \(2,\), found \(3,\)"):
        in_workspace(geom, np.zeros(3))


@pytest.mark.parametrize("max_cable_mm", [1200.0, 600.0])
def test_contains_points_is_the_polygon_and_the_cable_limits(geom: CdprGeometry,
                                                             max_cable_mm: float) -> None:
    # Reference: the point-to-edge distance of the C_i polygon (its edges as segments,
    # not the class's normals) and the cable lengths of the inverse kinematics.
    g = dataclasses.replace(_perturbed(geom, seed=3), max_cable_length_mm=max_cable_mm)
    rng = np.random.default_rng(4)
    pts = np.concatenate([rng.uniform(-450.0, 450.0, (3000, 2)),
                          [[math.nan, 0.0], [0.0, math.inf]]])
    c = g.cable_constants_mm
    order = np.argsort(np.arctan2(c[:, 1] - c[:, 1].mean(), c[:, 0] - c[:, 0].mean()))
    ring = c[order]

    def reference(p: np.ndarray) -> bool:
        if not np.all(np.isfinite(p)):
            return False
        for a, b in zip(ring, np.roll(ring, -1, axis=0), strict=True):
            edge, rel = b - a, p - a
            cross = edge[0] * rel[1] - edge[1] * rel[0]  # > 0: left of a CCW edge, inside
            if cross / np.linalg.norm(edge) < g.workspace_margin_mm - 1e-6:
                return False
        lengths = inverse_kinematics(g, p)
        return bool(np.all(lengths >= g.min_cable_length_mm - 1e-6)
                    and np.all(lengths <= g.max_cable_length_mm + 1e-6))

    got = g.contains_points(pts)
    assert got.shape == (len(pts),)
    assert got.tolist() == [reference(p) for p in pts]
    assert got.tolist() == [g.contains(p) for p in pts]
    assert 0 < got.sum() < len(pts)


def test_nearest_reachable(geom: CdprGeometry) -> None:
    assert nearest_reachable(geom, np.array([500.0, 100.0]), np.zeros(2)) == pytest.approx(
        [331.5, 100.0])
    assert nearest_reachable(geom, np.array([900.0, 900.0]), np.zeros(2)) == pytest.approx(
        [331.5, 331.5])
    inside = np.array([12.0, -3.0])
    assert np.all(nearest_reachable(geom, inside, np.zeros(2)) == inside)
    short = dataclasses.replace(geom, max_cable_length_mm=600.0)
    p = nearest_reachable(short, np.array([-330.0, -330.0]), np.zeros(2))
    assert short.contains(p)
    assert np.max(inverse_kinematics(short, p)) == pytest.approx(600.0, abs=1e-3)


def test_bad_geometry_says_what_arrived() -> None:
    with pytest.raises(ValueError, match=r"anchors_mm: expected shape \(4, 2\), found \(3, 2\)"):
        CdprGeometry(anchors_mm=np.zeros((3, 2)), attachments_mm=np.zeros((4, 2)))
    with pytest.raises(ValueError, match="drum_radius_mm"):
        CdprGeometry.square_frame(drum_radius_mm=0.0)
    with pytest.raises(ValueError, match="home_xy_mm"):
        CdprGeometry.square_frame(home_xy_mm=(390.0, 0.0))
    with pytest.raises(ValueError, match="leaves no workspace"):
        CdprGeometry.square_frame(workspace_margin_mm=500.0)
    with pytest.raises(ValueError, match=r"lengths_mm: expected shape \(4,\)"):
        forward_kinematics(CdprGeometry.square_frame(), np.zeros(3))
