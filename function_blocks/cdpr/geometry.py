"""Geometry of a planar four-cable robot and the cable-length <-> encoder-count mapping.

Frame convention: x, y in mm in the robot plane, origin wherever the anchors put it
(``square_frame`` centres the frame on the origin). Corner order: counter-clockwise from
bottom-left (0 = (-x, -y), 1 = (+x, -y), 2 = (+x, +y), 3 = (-x, +y)). Any other order
works as well: the forward kinematics picks its own cable pairing (see
:attr:`CdprGeometry.fk_pairs`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import numpy.typing as npt

FloatArray = npt.NDArray[np.float64]

_PAIRINGS: tuple[tuple[tuple[int, int], tuple[int, int]], ...] = (
    ((0, 1), (2, 3)),
    ((0, 2), (1, 3)),
    ((0, 3), (1, 2)),
)


def _as_array(name: str, value: Any, shape: tuple[int, ...]) -> FloatArray:
    arr = np.array(value, dtype=np.float64)
    if arr.shape != shape:
        raise ValueError(f"{name}: expected shape {shape}, found {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name}: expected finite numbers, found {arr.tolist()}")
    return arr


@dataclass(frozen=True, eq=False)
class CdprGeometry:
    """Nominal geometry of a planar 4-cable robot with a translating (non-rotating) EE.

    Treat an instance as immutable; derive variants with :func:`dataclasses.replace`
    (the derived constants are recomputed).

    Parameters
    ----------
    anchors_mm
        (4, 2) frame anchor points A_i (cable exit points of the pulleys), mm.
    attachments_mm
        (4, 2) EE attachment points D_i relative to the EE centre, mm.
    drum_radius_mm
        Winch drum radius, mm (cable paid out per drum turn = 2 pi r).
    gear_ratio
        Motor turns per drum turn.
    counts_per_turn
        Encoder counts per motor turn.
    winding_sign
        +1: positive counts shorten the cable; -1: they lengthen it. A scalar, or (4,)
        for mirrored winches.
    home_xy_mm
        (2,) EE centre position at which all drive counts are 0 (after homing), mm.
    workspace_margin_mm
        Minimum distance of the EE centre from the edges of the polygon of the
        C_i = A_i - D_i points (keeps the cables in tension and away from the frame).
    min_cable_length_mm, max_cable_length_mm
        Allowed cable length range, mm.

    Raises
    ------
    ValueError
        When a field has a wrong shape or value, or the home position is outside the
        workspace.
    """

    anchors_mm: FloatArray
    attachments_mm: FloatArray
    drum_radius_mm: float = 20.0
    gear_ratio: float = 10.0
    counts_per_turn: float = 4096.0
    winding_sign: float | FloatArray = 1.0
    home_xy_mm: FloatArray = field(default_factory=lambda: np.zeros(2))
    workspace_margin_mm: float = 50.0
    min_cable_length_mm: float = 20.0
    max_cable_length_mm: float = 1200.0

    # Derived constants, computed once in __post_init__.
    cable_constants_mm: FloatArray = field(init=False, repr=False)
    """(4, 2) C_i = A_i - D_i (Eq. 15): cable i runs from S to C_i."""
    home_lengths_mm: FloatArray = field(init=False, repr=False)
    """(4,) cable lengths at ``home_xy_mm``."""
    counts_per_mm: FloatArray = field(init=False, repr=False)
    """(4,) signed counts per mm of cable shortening."""
    fk_pairs: tuple[tuple[int, int], tuple[int, int]] = field(init=False, repr=False)
    """The two cable pairs (p, q), (r, s) whose squared-length differences Eq. 16 uses."""
    fk_matrix_inv: FloatArray = field(init=False, repr=False)
    """(2, 2) inverse of [[C_q - C_p], [C_s - C_r]]."""
    fk_offsets: FloatArray = field(init=False, repr=False)
    """(2,) -|C_p|^2 + |C_q|^2 and -|C_r|^2 + |C_s|^2 of Eq. 16."""
    hull_normals: FloatArray = field(init=False, repr=False)
    """(4, 2) inward unit normals of the C polygon edges."""
    hull_offsets_mm: FloatArray = field(init=False, repr=False)
    """(4,) n_j . x >= offset_j + margin defines the workspace polygon."""
    workspace_vertices_mm: FloatArray = field(init=False, repr=False)
    """(4, 2) vertices of the polygon shrunk by the margin, counter-clockwise."""

    def __post_init__(self) -> None:
        anchors = _as_array("anchors_mm", self.anchors_mm, (4, 2))
        attachments = _as_array("attachments_mm", self.attachments_mm, (4, 2))
        home = _as_array("home_xy_mm", self.home_xy_mm, (2,))
        sign = np.broadcast_to(np.asarray(self.winding_sign, dtype=np.float64), (4,)).copy()
        if not np.all(np.isin(sign, (-1.0, 1.0))):
            raise ValueError(f"winding_sign: expected +1 or -1, found {sign.tolist()}")
        for name in ("drum_radius_mm", "gear_ratio", "counts_per_turn"):
            value = float(getattr(self, name))
            if not (math.isfinite(value) and value > 0.0):
                raise ValueError(f"{name}: expected a positive number, found {value}")
        if not self.workspace_margin_mm >= 0.0:
            raise ValueError(
                f"workspace_margin_mm: expected >= 0, found {self.workspace_margin_mm}"
            )
        if not 0.0 <= self.min_cable_length_mm < self.max_cable_length_mm:
            raise ValueError(
                "expected 0 <= min_cable_length_mm < max_cable_length_mm, found "
                f"{self.min_cable_length_mm} and {self.max_cable_length_mm}"
            )
        setattr_ = object.__setattr__
        setattr_(self, "anchors_mm", anchors)
        setattr_(self, "attachments_mm", attachments)
        setattr_(self, "home_xy_mm", home)
        setattr_(self, "winding_sign", sign)

        c = anchors - attachments
        setattr_(self, "cable_constants_mm", c)
        setattr_(self, "home_lengths_mm", np.linalg.norm(c - home, axis=1))
        mm_per_count = 2.0 * math.pi * self.drum_radius_mm / (
            self.gear_ratio * self.counts_per_turn
        )
        setattr_(self, "counts_per_mm", sign / mm_per_count)
        self._set_fk_pairing(c)
        self._set_workspace(c)
        if not self.contains(home):
            raise ValueError(
                f"home_xy_mm: {home.tolist()} is outside the workspace "
                "(margin or cable-length limits)"
            )

    def _set_fk_pairing(self, c: FloatArray) -> None:
        # Eq. 16 pairs cables (1,2) and (3,4). With corners in cyclic order these are
        # opposite edges of a rectangle, whose difference vectors are parallel: the
        # 2x2 system is singular. Choose the pairing with the best-conditioned matrix;
        # for a cyclic corner order this is the two diagonals (0,2), (1,3).
        best: tuple[float, tuple[tuple[int, int], tuple[int, int]], FloatArray] | None = None
        for pairing in _PAIRINGS:
            (p, q), (r, s) = pairing
            m = np.array([c[q] - c[p], c[s] - c[r]])
            norms = np.linalg.norm(m, axis=1)
            if np.any(norms == 0.0):
                continue
            quality = abs(float(np.linalg.det(m))) / float(norms[0] * norms[1])
            if best is None or quality > best[0] + 1e-12:
                best = (quality, pairing, m)
        if best is None or best[0] < 1e-6:
            raise ValueError("anchors_mm/attachments_mm: degenerate geometry (collinear points)")
        _, pairing, m = best
        (p, q), (r, s) = pairing
        k = np.sum(c * c, axis=1)
        object.__setattr__(self, "fk_pairs", pairing)
        object.__setattr__(self, "fk_matrix_inv", np.linalg.inv(m))
        object.__setattr__(self, "fk_offsets", np.array([k[q] - k[p], k[s] - k[r]]))

    def _set_workspace(self, c: FloatArray) -> None:
        centre = c.mean(axis=0)
        angles = np.arctan2(c[:, 1] - centre[1], c[:, 0] - centre[0])
        ring = c[np.argsort(angles)]
        edges = np.roll(ring, -1, axis=0) - ring
        # Counter-clockwise ring: the inward normal is the edge turned left.
        normals = np.stack([-edges[:, 1], edges[:, 0]], axis=1)
        normals /= np.linalg.norm(normals, axis=1, keepdims=True)
        offsets = np.sum(normals * ring, axis=1)
        if np.any(normals @ centre - offsets <= 0.0):
            raise ValueError("anchors_mm/attachments_mm: the C_i = A_i - D_i are not convex")
        shifted = offsets + self.workspace_margin_mm
        vertices = np.empty((4, 2))
        for j in range(4):
            # Vertex j of the shrunk polygon: intersection of edges j-1 and j.
            a = np.array([normals[j - 1], normals[j]])
            vertices[j] = np.linalg.solve(a, np.array([shifted[j - 1], shifted[j]]))
        if np.any(normals @ vertices.T - shifted[:, None] < -1e-9):
            raise ValueError(
                f"workspace_margin_mm: {self.workspace_margin_mm} leaves no workspace"
            )
        object.__setattr__(self, "hull_normals", normals)
        object.__setattr__(self, "hull_offsets_mm", offsets)
        object.__setattr__(self, "workspace_vertices_mm", vertices)

    @classmethod
    def square_frame(
        cls,
        size_mm: float = 800.0,
        ee_size_mm: float = 37.0,
        *,
        drum_radius_mm: float = 20.0,
        gear_ratio: float = 10.0,
        counts_per_turn: float = 4096.0,
        winding_sign: float = 1.0,
        home_xy_mm: tuple[float, float] = (0.0, 0.0),
        workspace_margin_mm: float = 50.0,
        min_cable_length_mm: float = 20.0,
        max_cable_length_mm: float | None = None,
    ) -> CdprGeometry:
        """A square frame centred on the origin, anchors at its corners, square EE.

        Parameters
        ----------
        size_mm
            Frame side, mm (anchors at (+-size/2, +-size/2)).
        ee_size_mm
            EE side, mm (attachments at the EE corners facing the anchors).
        max_cable_length_mm
            Defaults to the frame diagonal.

        Returns
        -------
        CdprGeometry
            In the corner order 0 = (-,-), 1 = (+,-), 2 = (+,+), 3 = (-,+).
        """
        corners = np.array([[-1.0, -1.0], [1.0, -1.0], [1.0, 1.0], [-1.0, 1.0]])
        return cls(
            anchors_mm=corners * (size_mm / 2.0),
            attachments_mm=corners * (ee_size_mm / 2.0),
            drum_radius_mm=drum_radius_mm,
            gear_ratio=gear_ratio,
            counts_per_turn=counts_per_turn,
            winding_sign=winding_sign,
            home_xy_mm=np.array(home_xy_mm, dtype=np.float64),
            workspace_margin_mm=workspace_margin_mm,
            min_cable_length_mm=min_cable_length_mm,
            max_cable_length_mm=(
                math.sqrt(2.0) * size_mm if max_cable_length_mm is None else max_cable_length_mm
            ),
        )

    def lengths_to_counts(self, lengths_mm: npt.ArrayLike) -> FloatArray:
        """Drive position counts (relative to homing) for the given cable lengths.

        Parameters
        ----------
        lengths_mm
            (4,) cable lengths, mm.

        Returns
        -------
        numpy.ndarray
            (4,) float counts; 0 at ``home_xy_mm``.
        """
        return (self.home_lengths_mm - np.asarray(lengths_mm, dtype=np.float64)) * (
            self.counts_per_mm
        )

    def counts_to_lengths(self, counts: npt.ArrayLike) -> FloatArray:
        """Cable lengths for the given drive position counts (relative to homing).

        Parameters
        ----------
        counts
            (4,) drive positions, counts (int or float).

        Returns
        -------
        numpy.ndarray
            (4,) cable lengths, mm.
        """
        return self.home_lengths_mm - np.asarray(counts, dtype=np.float64) / self.counts_per_mm

    def contains(self, ee_xy_mm: FloatArray) -> bool:
        """Whether the EE centre is inside the workspace (margin and cable-length limits).

        Parameters
        ----------
        ee_xy_mm
            (2,) EE centre, mm.
        """
        x = float(ee_xy_mm[0])
        y = float(ee_xy_mm[1])
        if not (math.isfinite(x) and math.isfinite(y)):
            return False
        # Floats broadcast against the (4,) constants: the cycle's one-point call pays
        # for no (N, 1) arrays.
        return bool(self._within(x, y))

    def contains_points(self, points_mm: npt.ArrayLike) -> npt.NDArray[np.bool_]:
        """:meth:`contains` of many EE centres at once.

        Parameters
        ----------
        points_mm
            (N, 2) EE centres, mm.

        Returns
        -------
        numpy.ndarray
            (N,) bool; False for a non-finite centre.
        """
        p = np.asarray(points_mm, dtype=np.float64).reshape(-1, 2)
        # (N, 1) columns broadcast against the (4,) constants.
        inside: npt.NDArray[np.bool_] = self._within(p[:, :1], p[:, 1:]) & np.all(
            np.isfinite(p), axis=1)
        return inside

    def _within(self, x: Any, y: Any) -> Any:
        """The workspace rule for EE centres ``x``, ``y`` (mm): floats, or (N, 1) arrays;
        a bool, or an (N,) bool array."""
        n = self.hull_normals
        limits = self.hull_offsets_mm + (self.workspace_margin_mm - 1e-9)
        dx = self.cable_constants_mm[:, 0] - x
        dy = self.cable_constants_mm[:, 1] - y
        lengths_sq = dx * dx + dy * dy
        lo = self.min_cable_length_mm
        hi = self.max_cable_length_mm
        return np.all((n[:, 0] * x + n[:, 1] * y >= limits)
                      & (lengths_sq >= lo * lo - 1e-9) & (lengths_sq <= hi * hi + 1e-9),
                      axis=-1)
