"""Field models: exact cylinder vs magpylib, gradients vs finite differences, dipole."""

from __future__ import annotations

import magpylib as magpy
import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from function_blocks.magnetics.cylinder import CylinderModel
from function_blocks.magnetics.dipole import DipoleModel
from function_blocks.magnetics.field_model import FieldModel
from function_blocks.magnetics.pose import axis_from_angles

BR_T = 1.32
D_MM, H_MM = 20.0, 10.0


def magpylib_field(points_mm: np.ndarray, axis: np.ndarray,
                   br_T: float = BR_T) -> np.ndarray:
    """magpylib v6 is SI: metres and tesla (polarization); convert to mm / mT."""
    magnet = magpy.magnet.Cylinder(polarization=(0.0, 0.0, br_T),
                                   dimension=(D_MM / 1000.0, H_MM / 1000.0))
    rot, _ = Rotation.align_vectors(np.atleast_2d(axis), [[0.0, 0.0, 1.0]])
    magnet.orientation = rot
    return np.asarray(magnet.getB(points_mm / 1000.0)) * 1000.0


def outside(points: np.ndarray, axis: np.ndarray, margin_mm: float = 0.3) -> np.ndarray:
    rot, _ = Rotation.align_vectors(np.atleast_2d(axis), [[0.0, 0.0, 1.0]])
    local = rot.inv().apply(points)
    rho = np.hypot(local[:, 0], local[:, 1])
    return (rho > D_MM / 2 + margin_mm) | (np.abs(local[:, 2]) > H_MM / 2 + margin_mm)


@pytest.mark.parametrize(("theta", "phi"), [(0.0, 0.0), (35.0, 120.0), (90.0, -40.0),
                                            (180.0, 0.0)])
def test_cylinder_matches_magpylib_at_random_points(theta: float, phi: float) -> None:
    rng = np.random.default_rng(7)
    axis = axis_from_angles(theta, phi)
    pts = rng.uniform(-80.0, 80.0, (1500, 3))
    pts = pts[outside(pts, axis)]
    model = CylinderModel(BR_T, D_MM, H_MM)
    got = model.field(pts, axis)
    ref = magpylib_field(pts, axis)
    rel = np.linalg.norm(got - ref, axis=1) / np.linalg.norm(ref, axis=1)
    assert rel.max() < 1e-6


def test_cylinder_on_and_near_axis_and_at_rim_radius() -> None:
    axis = np.array([0.0, 0.0, 1.0])
    model = CylinderModel(BR_T, D_MM, H_MM)
    z = np.array([5.5, 8.0, 35.0, 80.0, -40.0, -6.0])
    pts = []
    for rho in (0.0, 1e-12, 1e-7, 1e-4, 0.05, 10.0):   # 10 mm = the magnet radius
        pts.extend([[rho * 0.6, rho * 0.8, zz] for zz in z])
    pts_a = np.array(pts)
    got = model.field(pts_a, axis)
    assert np.all(np.isfinite(got))
    ref = magpylib_field(pts_a, axis)
    scale = np.linalg.norm(ref, axis=1)
    np.testing.assert_array_less(np.linalg.norm(got - ref, axis=1), 1e-6 * scale + 1e-12)
    # Exactly on the axis the field is axial and equals the closed form of a solenoid.
    zz = 35.0
    a, b = D_MM / 2, H_MM / 2
    bz = 1000 * BR_T / 2 * ((zz + b) / np.hypot(zz + b, a) - (zz - b) / np.hypot(zz - b, a))
    on_axis = model.field(np.array([[0.0, 0.0, zz]]), axis)[0]
    assert on_axis[2] == pytest.approx(bz, rel=1e-13)
    assert abs(on_axis[0]) < 1e-12 and abs(on_axis[1]) < 1e-12


def numeric_gradient(model: CylinderModel | DipoleModel, pts: np.ndarray,
                     axis: np.ndarray, h_mm: float = 1e-4) -> np.ndarray:
    grad = np.empty((pts.shape[0], 3, 3))
    for j in range(3):
        e = np.zeros(3)
        e[j] = h_mm
        grad[:, :, j] = (model.field(pts + e, axis) - model.field(pts - e, axis)) / (2 * h_mm)
    return grad


@pytest.mark.parametrize("model", [CylinderModel(BR_T, D_MM, H_MM),
                                   DipoleModel(BR_T, D_MM, H_MM)])
def test_gradient_matches_central_differences(model: CylinderModel | DipoleModel) -> None:
    rng = np.random.default_rng(11)
    axis = axis_from_angles(40.0, 75.0)
    pts = rng.uniform(-60.0, 60.0, (400, 3))
    pts = pts[outside(pts, axis, margin_mm=2.0)]
    # Add on-axis and near-axis points above and below.
    extra = np.outer([0.0, 1e-9, 1e-5, 0.01], [1.0, 0.0, 0.0])
    extra = np.vstack([extra + 30.0 * axis, extra - 45.0 * axis])
    pts = np.vstack([pts, extra])
    field, grad = model.field_and_gradient(pts, axis)
    np.testing.assert_allclose(field, model.field(pts, axis), rtol=1e-12, atol=1e-12)
    num = numeric_gradient(model, pts, axis)
    scale = np.abs(grad).max(axis=(1, 2))
    err = np.abs(grad - num).max(axis=(1, 2)) / scale
    assert err.max() < 1e-6
    # Outside the magnet the gradient is symmetric (curl-free) and traceless (div-free).
    np.testing.assert_allclose(grad, grad.transpose(0, 2, 1), atol=1e-9 * scale.max())
    np.testing.assert_allclose(np.trace(grad, axis1=1, axis2=2), 0.0, atol=1e-9 * scale.max())


def test_dipole_is_a_few_percent_off_at_40_mm() -> None:
    axis = np.array([0.0, 0.0, 1.0])
    cyl = CylinderModel(BR_T, D_MM, H_MM)
    dip = DipoleModel(BR_T, D_MM, H_MM)
    # The array seen from a magnet 40 mm above its centre (points relative to magnet).
    ix, iy = np.meshgrid(np.arange(5), np.arange(5))
    pts = np.column_stack([(ix.ravel() - 2) * 8.0, (iy.ravel() - 2) * 8.0, np.full(25, -40.0)])
    bz_cyl = cyl.field(pts, axis)[:, 2]
    bz_dip = dip.field(pts, axis)[:, 2]
    rel = np.abs(bz_dip - bz_cyl) / np.abs(bz_cyl).max()
    assert 0.005 < rel.max() < 0.08
    # And far away they agree (both are the same moment).
    far = np.array([[0.0, 0.0, -400.0], [300.0, 100.0, 200.0]])
    diff = np.linalg.norm(dip.field(far, axis) - cyl.field(far, axis), axis=1)
    assert np.all(diff < 2e-3 * np.linalg.norm(cyl.field(far, axis), axis=1))


def test_field_is_linear_in_remanence() -> None:
    pts = np.array([[3.0, 4.0, -40.0], [20.0, -5.0, -30.0]])
    axis = axis_from_angles(20.0, 10.0)
    np.testing.assert_allclose(CylinderModel(0.66).field(pts, axis) * 2.0,
                               CylinderModel(1.32).field(pts, axis), rtol=1e-13)
    np.testing.assert_allclose(CylinderModel(1.0).field(pts, axis),
                               magpylib_field(pts, axis, 1.0), rtol=1e-6)


def test_bad_dimensions_are_rejected() -> None:
    with pytest.raises(ValueError, match=r"found 0\.0"):
        CylinderModel(1.32, 0.0, 10.0)


def test_gradient_is_finite_at_the_rim_radius_and_on_the_axis() -> None:
    # rho = a gives gamma = 0 (R_J's pole, removed by its zero weight); z -> +-h/2 there
    # drives kc -> 0. Both must stay finite and agree with field().
    model = CylinderModel(BR_T, D_MM, H_MM)
    axis = np.array([0.0, 0.0, 1.0])
    pts = np.array([[10.0, 0.0, 5.0 + 1e-9], [10.0, 0.0, 5.0], [0.0, 10.0, -5.0],
                    [6.0, 8.0, 35.0], [10.0, 0.0, 0.0], [0.0, 0.0, 5.0], [0.0, 0.0, -30.0],
                    [1e-300, 0.0, 30.0], [300.0, 100.0, 200.0]])
    field, grad = model.field_and_gradient(pts, axis)
    assert np.all(np.isfinite(field)) and np.all(np.isfinite(grad))
    np.testing.assert_allclose(field, model.field(pts, axis), rtol=1e-12, atol=1e-12)
    # Away from the edge itself (rows 3 and 5 on: rim radius, axis, far away) the
    # closed form stays exact.
    rows = [3, 5, 6, 7, 8]
    ref = magpylib_field(pts[rows], axis)
    err = np.linalg.norm(field[rows] - ref, axis=1) / np.linalg.norm(ref, axis=1)
    assert err.max() < 1e-10


@pytest.mark.parametrize("model", [CylinderModel(BR_T, D_MM, H_MM),
                                   DipoleModel(BR_T, D_MM, H_MM)])
def test_projected_gradient_matches_full_gradient(model: CylinderModel | DipoleModel,
                                                  ) -> None:
    # The narrow method must be the full gradient contracted with the sensor axes,
    # for one shared axis (3,) and per-point axes (N, 3), at random poses.
    rng = np.random.default_rng(11)
    for _ in range(20):
        axis = rng.normal(size=3)
        axis /= np.linalg.norm(axis)
        pts = rng.uniform(-80.0, 80.0, (200, 3))
        pts = pts[outside(pts, axis)]
        # A few points on and next to the magnet axis (rho = 0 and rho ~ 1e-9 mm).
        along = rng.uniform(20.0, 80.0, (4, 1)) * axis
        pts = np.vstack([pts, along, along + 1e-9 * np.cross(axis, [1.0, 0.0, 0.0])])
        field, grad = model.field_and_gradient(pts, axis)
        tol = 1e-12 * np.abs(grad).max(axis=(1, 2))[:, None]
        per_point = rng.normal(size=pts.shape)
        per_point /= np.linalg.norm(per_point, axis=1)[:, None]
        for sensor_axes in (np.array([0.0, 0.0, 1.0]), per_point[0], per_point):
            want = np.einsum("ni,nij->nj", np.broadcast_to(sensor_axes, pts.shape), grad)
            for f, p in (model.field_and_projected_gradient(pts, axis, sensor_axes),
                         FieldModel.field_and_projected_gradient(model, pts, axis,
                                                                 sensor_axes)):
                assert f.shape == p.shape == pts.shape
                assert np.all(np.abs(f - field) <= 1e-12 * np.abs(field).max(axis=1)[:, None])
                assert np.all(np.abs(p - want) <= tol)
