"""Physics twin: error statistics, saturation, exact field vs magpylib, baseline removal."""

from __future__ import annotations

import csv
from pathlib import Path

import magpylib as magpy
import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from function_blocks.cdpr.geometry import CdprGeometry
from function_blocks.cdpr.kinematics import inverse_kinematics
from tools.twin.adc_quantizer import AdcQuantizer
from tools.twin.error_model import ErrorModel
from tools.twin.hall_array import HallArray
from tools.twin.magnet_field import CylinderBzField, CylinderMagnet, axis_from_angles
from tools.twin.plant import PhysicsTwin
from tools.twin.recording import record_scenario, write_scenario_recording
from tools.twin.scenarios import build_scenario


@pytest.fixture(scope="module")
def geom() -> CdprGeometry:
    return CdprGeometry.square_frame()


def test_hall_array_layout() -> None:
    p = HallArray().positions_mm()
    assert p.shape == (25, 3)
    np.testing.assert_allclose(p[0], [-16, -16, 0])
    np.testing.assert_allclose(p[7], [0, -8, 0])  # NN = 5*iy + ix: ix=2, iy=1
    np.testing.assert_allclose(p[24], [16, 16, 0])


@pytest.mark.parametrize("pos,theta,phi", [((0, 0, 40), 0, 0), ((5, -3, 45), 30, 20),
                                           ((30, 12, 70), 85, -140), ((-8, 8, 36), 170, 60)])
def test_field_matches_direct_magpylib(pos: tuple[float, float, float], theta: float,
                                       phi: float) -> None:
    magnet = CylinderMagnet(20.0, 10.0, 1.32)
    sensors = HallArray().positions_mm()
    bz = CylinderBzField(magnet, sensors).bz_mT(np.array(pos, float), theta, phi)
    rot = Rotation.align_vectors([axis_from_angles(theta, phi)], [[0, 0, 1]])[0]
    ref = magpy.magnet.Cylinder(polarization=(0, 0, 1.32),  # type: ignore[no-untyped-call]
                                dimension=(0.02, 0.01),
                                position=np.array(pos) / 1000, orientation=rot)
    expected = ref.getB(sensors / 1000)[:, 2] * 1000  # type: ignore[no-untyped-call]
    np.testing.assert_allclose(bz, expected, rtol=1e-9, atol=1e-9)


def test_error_model_statistics_seeded() -> None:
    draw = ErrorModel.standard().draw(seed=11, n_sensors=20000)
    assert np.all(np.abs(draw.hall_offset_mT) <= 0.05)
    assert np.std(draw.hall_offset_mT) == pytest.approx(0.05 / np.sqrt(3), rel=0.03)
    assert np.all(np.abs(draw.hall_gain - 1) <= 0.005)
    assert np.std(draw.hall_gain) == pytest.approx(0.005 / np.sqrt(3), rel=0.03)
    assert draw.drum_radius_scale == pytest.approx(1.001)
    big = ErrorModel.standard().draw(seed=11, n_sensors=25, n_anchors=20000)
    assert np.std(big.anchor_error_mm) == pytest.approx(0.3, rel=0.03)
    out = np.zeros(20000)
    draw.measured_mT(np.zeros(20000), out)
    resid = out - (-0.045 * draw.hall_gain + draw.hall_offset_mT)
    assert np.std(resid) == pytest.approx(0.010, rel=0.03)
    again = ErrorModel.standard().draw(seed=11, n_sensors=20000)
    np.testing.assert_array_equal(again.hall_offset_mT, draw.hall_offset_mT)
    other = ErrorModel.standard().draw(seed=12, n_sensors=20000)
    assert not np.array_equal(other.hall_offset_mT, draw.hall_offset_mT)


def test_error_model_overrides_and_none() -> None:
    m = ErrorModel.standard(hall_noise_mT=0.02)
    assert m.hall_noise_mT == 0.02 and m.hall_gain_rel == 0.005
    z = ErrorModel.none()
    assert z.hall_noise_mT == 0 and z.anchor_sigma_mm == 0 and z.earth_bz_mT == 0
    assert ErrorModel.named("none") == z
    with pytest.raises(ValueError, match="found -1"):
        ErrorModel.standard(hall_noise_mT=-1.0)
    with pytest.raises(ValueError, match="found 'x'"):
        ErrorModel.named("x")


def test_counts_saturate_int16() -> None:
    q = AdcQuantizer(40.0, 32767)
    counts = q.to_counts(np.array([0.0, 20.0, 40.0, 55.0, -39.999, -80.0, np.inf]))
    assert counts.dtype == np.int16
    assert counts.tolist() == [0, 16384, 32767, 32767, -32766, -32768, 32767]


def test_twin_counts_saturate_when_magnet_close(geom: CdprGeometry) -> None:
    plan = build_scenario("static")
    twin = PhysicsTwin(geom, CylinderMagnet(remanence_T=9.0), scenario=plan,
                       error_model=ErrorModel.none())
    assert twin.truth().bz_true_mT.max() > 40.0
    assert twin.adc_counts().max() == 32767


def test_exact_counts_with_no_errors(geom: CdprGeometry) -> None:
    twin = PhysicsTwin(geom, scenario="rotation", error_model=ErrorModel.none())
    truth = twin.step(3.0, np.zeros(4))
    counts = twin.adc_counts()
    field = twin.quantizer.to_field_mT(counts)
    np.testing.assert_allclose(field, truth.bz_true_mT, atol=0.5 * twin.quantizer.mT_per_count)
    np.testing.assert_allclose(truth.ee_xy_mm, [0, 0], atol=1e-9)


def test_baseline_removal_recovers_field_within_noise(geom: CdprGeometry) -> None:
    model = ErrorModel.standard(hall_gain_rel=0.0)
    twin = PhysicsTwin(geom, scenario="helical", error_model=model, seed=5)
    q = twin.quantizer
    base = np.mean([q.to_field_mT(twin.baseline_counts()) for _ in range(400)], axis=0)
    np.testing.assert_allclose(base, twin.background_mT(), atol=0.0025)
    errs = []
    for k in range(200):
        truth = twin.step(0.05 * k, np.zeros(4))
        errs.append(q.to_field_mT(twin.adc_counts()) - base - truth.bz_true_mT)
    e = np.array(errs)
    assert abs(e.mean()) < 0.002
    assert e.std() == pytest.approx(0.010, rel=0.1)  # noise + quantization only


def test_magnet_absent_reads_background(geom: CdprGeometry) -> None:
    twin = PhysicsTwin(geom, scenario="static", error_model=ErrorModel.standard(hall_noise_mT=0.0))
    twin.set_magnet_present(False)
    truth = twin.step(1.0, np.zeros(4))
    assert not truth.magnet_present
    np.testing.assert_allclose(twin.quantizer.to_field_mT(twin.adc_counts()),
                               twin.background_mT(), atol=twin.quantizer.mT_per_count)


def test_true_geometry_differs_and_ee_from_counts(geom: CdprGeometry) -> None:
    twin = PhysicsTwin(geom, scenario="intestine", seed=3)
    assert not np.array_equal(twin.true_geometry.anchors_mm, geom.anchors_mm)
    assert twin.true_geometry.drum_radius_mm == pytest.approx(20.0 * 1.001)
    target = np.array([100.0, -50.0])
    counts = geom.lengths_to_counts(inverse_kinematics(geom, target))
    truth = twin.step(10.0, counts)
    err = np.linalg.norm(truth.ee_xy_mm - target)
    assert 0.01 < err < 3.0  # robot errors show but stay small
    np.testing.assert_allclose(truth.magnet_array_mm[:2],
                               truth.magnet_global_mm[:2] - truth.ee_xy_mm)
    ideal = PhysicsTwin(geom, scenario="intestine", error_model=ErrorModel.none())
    np.testing.assert_allclose(ideal.step(10.0, counts).ee_xy_mm, target, atol=1e-6)
    with pytest.raises(ValueError, match=r"expected shape \(4,\), found \(3,\)"):
        twin.step(0.0, np.zeros(3))


def test_twin_deterministic(geom: CdprGeometry) -> None:
    a = PhysicsTwin(geom, scenario="helical", seed=9)
    b = PhysicsTwin(geom, scenario="helical", seed=9)
    for k in range(5):
        a.step(k * 0.01, np.zeros(4))
        b.step(k * 0.01, np.zeros(4))
        np.testing.assert_array_equal(a.adc_counts(), b.adc_counts())


def test_recording_files(tmp_path: Path, geom: CdprGeometry) -> None:
    readings = tmp_path / "readings.csv"
    truth = tmp_path / "truth.csv"
    rec = write_scenario_recording("helical", readings, truth, geometry=geom, duration_s=1.0,
                                   seed=4, baseline_samples=20)
    with open(readings, newline="") as fh:
        rows = list(csv.reader(fh))
    assert rows[0] == ["t_s"] + [f"hes{i:02d}" for i in range(25)]
    assert len(rows) == 1 + 101 and float(rows[-1][0]) == pytest.approx(1.0)
    with open(truth, newline="") as fh:
        trows = list(csv.reader(fh))
    assert trows[0][:6] == ["t_s", "x_mm", "y_mm", "z_mm", "theta_deg", "phi_deg"]
    assert float(trows[1][3]) == pytest.approx(50.0)
    assert rec.readings_mT[0].max() > 5.0  # magnet 50 mm over the centre: several mT


def test_recording_follow_keeps_offset_within_deadband(geom: CdprGeometry) -> None:
    rec = record_scenario("intestine", geometry=geom, duration_s=8.0, seed=1,
                          error_model=ErrorModel.none(), baseline_samples=5)
    offset = np.hypot(rec.magnet_array_mm[:, 0], rec.magnet_array_mm[:, 1])
    assert offset.max() <= 3.0 + 18.53 * 0.01 + 1e-6
    assert np.ptp(rec.ee_xy_mm[:, 0]) > 10.0
