#!/usr/bin/env python3
"""SYNTHETIC demo population for `morphage aging build-model` (numpy, scipy, PIL).

Nothing this script writes is measured data. It fabricates a population of registered faces
(same mesh connectivity, same UV layout) with textures and attributes (age, weight) so that the
aging pipeline can be built and demonstrated end to end without real scans. The effects are
hand-made approximations of what the aging literature describes (sagging jowls, drooping lids,
deeper nasolabial folds, hollow cheeks, a longer nose, thinner lips; yellowing, age spots, uneven
pigmentation) with amplitudes picked to be visible, not fitted to anything.

Template: tests/data/canonical_face.obj (MediaPipe canonical face, Apache-2.0, see
tests/data/LICENSES.md; 468 vertices, cm, +y up, face looks down +z, per-vertex UVs with v up)
refined by two steps of Loop subdivision (boundary rules of Loop 1987 / Hoppe et al. 1994:
boundary edges get midpoints, boundary vertices 3/4 v + 1/8 (two boundary neighbours)); UVs
are subdivided linearly (edge midpoints, original vertices keep theirs). The original 468
vertices keep their indices 0..467, so MediaPipe landmark indices stay valid.

Shape of person i of age a and weight w (all displacements in cm, in the template frame):

    x = template + identity_i + age_effect(a) + weight_effect(w)

  identity_i       12 smooth Gaussian-RBF bumps along the (1.2 cm smoothed) template normals
                   (sigma 1.2-3 cm, amplitude 0.3 cm * N(0, 1) clipped to +-0.6 cm, mirrored to
                   the other side with 70-100 % of the amplitude, sum soft-limited to +-0.8 cm) plus a global width/height/depth scaling in
                   [0.95, 1.05] about the template centroid.
  age_effect(a)    t(a) = (max(0, a - 25) / 60)^1.3 (0 up to 25, 1 at 85) times the sum of the
                   left-right symmetric fields below (amplitudes quoted at t = 1).
  weight_effect(w) fullness f(w) = (w - 50) / 60 (0 at 50 kg, 1 at 110 kg) times 0.6 cm along
                   the normals in the cheek, jaw and submental regions.

Landmarks are template vertices found by their UVs in the layout of the wrinkle-curve generator
(include/morphage/synth/synthetic_curves.hpp; image v, down, converted to OBJ v = 1 - v).

Texture (RGB, S x S, template UV domain, image row 0 = v 1): per-person base skin tone (light to
medium), rosier cheeks, red lips, darker brows, painted eyes (sclera, iris, pupil), slightly
darker eyelids; with age: yellowing and desaturation, lips losing redness, darker under-eye
circles, brown age spots (count and contrast growing after ~50) and uneven pigmentation noise.
No wrinkles: the wrinkle model adds those. `skin_detail.png` is a separate 256 x 256 periodic
(seamlessly tileable) gray patch of pores and fine cross-hatched lines for quilting.

Skulls (skulls/<id>.obj, skull_template.obj, demo_skull.obj) are a SYNTHETIC bone-surface proxy for
face from skull (thesis 6.2): the template moved 0.6 cm inwards along its smoothed normals plus the
person's identity field; age and weight act only on the soft tissue over it. Not a real skull.

Also written: attributes.csv (age ~ U[20, 85], weight ~ U[50, 110] kg, independent), curves.json
(from `morphage wrinkles synth-curves`, same UV layout), a held-out demo face (age 30, 70 kg,
another seed) and population.json describing it all. Deterministic for a seed. The output folder
is written next to the target and renamed into place, so a failed run leaves no half folder.

usage: make_population.py --out DIR [--faces 80] [--seed 1] [--texture-size 1024]
                          [--morphage PATH] [--template OBJ] [--quiet]
  --morphage defaults to $MORPHAGE, else build/release/bin/morphage, else build/default/bin/morphage.
"""

import argparse
import csv
import io
import json
import math
import os
import shutil
import subprocess
import sys
import tempfile
import time

import numpy as np
from PIL import Image, ImageDraw

REPO = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

# ----------------------------------------------------------------------------------------------
# Layout (image-v, as in synthetic_curves.hpp; right side of the face = u < 0.5 = -x)
# ----------------------------------------------------------------------------------------------
UV = {
    "eye_outer": (0.28, 0.376),
    "eye_inner": (0.419, 0.387),
    "upper_lid_crease": (0.35, 0.335),
    "mouth_corner": (0.38, 0.695),
    "nose_wing": (0.40, 0.55),
    "nasolabial_top": (0.392, 0.545),
    "nasolabial_bottom": (0.345, 0.735),
    "chin": (0.50, 0.95),
    "forehead": (0.50, 0.19),
    "jowl": (0.31, 0.80),
    "jaw": (0.20, 0.83),
    "cheek_hollow": (0.24, 0.60),
    "cheek_full": (0.27, 0.64),
    "cheek_rosy": (0.28, 0.56),
    "nose_tip": (0.50, 0.527),
    "mouth_centre": (0.50, 0.694),
}

# MediaPipe contours (vertex indices of the canonical mesh, right side; mirrored by MIRROR pairs)
LIPS_OUTER = [61, 146, 91, 181, 84, 17, 314, 405, 321, 375, 291, 409, 270, 269, 267, 0, 37, 39, 40, 185]
EYE_R = [33, 7, 163, 144, 145, 153, 154, 155, 133, 173, 157, 158, 159, 160, 161, 246]
EYE_L = [263, 249, 390, 373, 374, 380, 381, 382, 362, 398, 384, 385, 386, 387, 388, 466]
BROW_R = [70, 63, 105, 66, 107, 55, 65, 52, 53, 46]
BROW_L = [300, 293, 334, 296, 336, 285, 295, 282, 283, 276]


def age_weight(a):
    """Age progression t(a) = (max(0, a - 25) / 60)^1.3: 0 up to age 25, 1 at 85, smooth."""
    return max(0.0, (a - 25.0) / 60.0) ** 1.3


def weight_fullness(w):
    """Body-weight fullness f(w) = (w - 50) / 60: 0 at 50 kg, 1 at 110 kg (not clipped)."""
    return (w - 50.0) / 60.0


# ----------------------------------------------------------------------------------------------
# Mesh I/O and subdivision
# ----------------------------------------------------------------------------------------------
def read_obj(path):
    """Reads v, vt and f (a/a b/b c/c, per-vertex UVs) of a triangle OBJ."""
    V, T, F = [], [], []
    with open(path) as fh:
        for line in fh:
            p = line.split()
            if not p:
                continue
            if p[0] == "v":
                V.append([float(x) for x in p[1:4]])
            elif p[0] == "vt":
                T.append([float(x) for x in p[1:3]])
            elif p[0] == "f":
                if len(p) != 4:
                    raise ValueError(f"{path}: only triangles are supported, got '{line.strip()}'")
                idx = [q.split("/") for q in p[1:]]
                if any(len(q) < 2 or q[0] != q[1] for q in idx):
                    raise ValueError(f"{path}: expected per-vertex UVs (f a/a b/b c/c), got '{line.strip()}'")
                F.append([int(q[0]) - 1 for q in idx])
    V, T, F = np.array(V), np.array(T), np.array(F, dtype=np.int64)
    if len(V) != len(T):
        raise ValueError(f"{path}: {len(V)} vertices but {len(T)} texture coordinates")
    return V, T, F


def obj_text(V, T, F, header):
    """OBJ text with v, vt and f a/a b/b c/c lines (1-based)."""
    out = io.StringIO()
    V = np.round(V, 6) + 0.0  # no "-0.000000"
    T = np.round(T, 6) + 0.0
    for h in header:
        out.write("# " + h + "\n")
    out.write("".join("v %.6f %.6f %.6f\n" % tuple(r) for r in V))
    out.write("".join("vt %.6f %.6f\n" % tuple(r) for r in T))
    f1 = F + 1
    out.write("".join("f %d/%d %d/%d %d/%d\n" % (a, a, b, b, c, c) for a, b, c in f1))
    return out.getvalue()


def loop_subdivide(V, T, F):
    """One step of Loop subdivision with boundary rules; UVs are subdivided linearly.

    Interior edge point 3/8 (a + b) + 1/8 (c + d); boundary edge point (a + b) / 2; interior
    vertex (1 - n beta) v + beta sum(neighbours), beta = (5/8 - (3/8 + cos(2 pi / n) / 4)^2) / n;
    boundary vertex 3/4 v + 1/8 (b1 + b2); vertices with != 2 boundary neighbours stay put.
    Face (a, b, c) -> (a, ab, ca), (b, bc, ab), (c, ca, bc), (ab, bc, ca): orientation kept.
    """
    nv = len(V)
    he = np.concatenate([F[:, [0, 1]], F[:, [1, 2]], F[:, [2, 0]]])  # half-edges
    opp = np.concatenate([F[:, 2], F[:, 0], F[:, 1]])
    key = np.sort(he, axis=1)
    uniq, inv, cnt = np.unique(key, axis=0, return_inverse=True, return_counts=True)
    inv = inv.ravel()
    if cnt.max() > 2:
        raise ValueError("non-manifold edge (shared by more than 2 triangles)")
    ne = len(uniq)
    boundary = cnt == 1
    # edge points
    opp_sum = np.zeros((ne, 3))
    np.add.at(opp_sum, inv, V[opp])
    a, b = uniq[:, 0], uniq[:, 1]
    E = np.where(boundary[:, None], 0.5 * (V[a] + V[b]), 0.375 * (V[a] + V[b]) + 0.125 * opp_sum)
    ET = 0.5 * (T[a] + T[b])
    # vertex points
    nb_sum = np.zeros((nv, 3))
    deg = np.zeros(nv)
    np.add.at(nb_sum, a, V[b]); np.add.at(nb_sum, b, V[a])
    np.add.at(deg, a, 1); np.add.at(deg, b, 1)
    bnb_sum = np.zeros((nv, 3))
    bdeg = np.zeros(nv)
    ba, bb = a[boundary], b[boundary]
    np.add.at(bnb_sum, ba, V[bb]); np.add.at(bnb_sum, bb, V[ba])
    np.add.at(bdeg, ba, 1); np.add.at(bdeg, bb, 1)
    n = np.maximum(deg, 1)
    beta = (0.625 - (0.375 + 0.25 * np.cos(2 * np.pi / n)) ** 2) / n
    Vn = (1 - n * beta)[:, None] * V + beta[:, None] * nb_sum
    isb = bdeg > 0
    Vn[isb] = V[isb]
    two = bdeg == 2
    Vn[two] = 0.75 * V[two] + 0.125 * bnb_sum[two]
    # faces
    nf = len(F)
    eid = inv.reshape(3, nf).T + nv  # edge of (0,1), (1,2), (2,0) per face
    ab, bc, ca = eid[:, 0], eid[:, 1], eid[:, 2]
    F2 = np.concatenate([
        np.stack([F[:, 0], ab, ca], 1), np.stack([F[:, 1], bc, ab], 1),
        np.stack([F[:, 2], ca, bc], 1), np.stack([ab, bc, ca], 1)])
    # keep the four children of a face together (face order f -> 4f..4f+3)
    F2 = F2.reshape(4, nf, 3).transpose(1, 0, 2).reshape(-1, 3)
    return np.vstack([Vn, E]), np.vstack([T, ET]), F2


def vertex_normals(V, F):
    """Area-weighted unit vertex normals."""
    fn = np.cross(V[F[:, 1]] - V[F[:, 0]], V[F[:, 2]] - V[F[:, 0]])
    N = np.zeros_like(V)
    for k in range(3):
        np.add.at(N, F[:, k], fn)
    return N / np.maximum(np.linalg.norm(N, axis=1, keepdims=True), 1e-12)


def smooth_normals(V, N, sigma):
    """Unit normals averaged with Gaussian weights over sigma cm: displacing along them cannot fold
    creases (nostrils, the mouth line) the way displacing along the raw vertex normals does."""
    out = np.empty_like(N)
    sq = np.sum(V * V, axis=1)
    for i in range(0, len(V), 1024):
        d2 = sq[i:i + 1024, None] + sq[None, :] - 2 * V[i:i + 1024] @ V.T
        out[i:i + 1024] = np.exp(-np.maximum(d2, 0) / (2 * sigma * sigma)) @ N
    return out / np.maximum(np.linalg.norm(out, axis=1, keepdims=True), 1e-12)


def check_template(V, T, F):
    """Raises if the refined template has degenerate or flipped triangles or UVs outside [0, 1]."""
    area3 = 0.5 * np.linalg.norm(np.cross(V[F[:, 1]] - V[F[:, 0]], V[F[:, 2]] - V[F[:, 0]]), axis=1)
    d1, d2 = T[F[:, 1]] - T[F[:, 0]], T[F[:, 2]] - T[F[:, 0]]
    area_uv = 0.5 * (d1[:, 0] * d2[:, 1] - d1[:, 1] * d2[:, 0])
    if area3.min() <= 1e-6 * area3.mean():
        raise ValueError(f"template: degenerate triangle (area {area3.min():.3g} cm^2)")
    if area_uv.min() <= 0:
        raise ValueError(f"template: {np.sum(area_uv <= 0)} triangles not counter-clockwise in UV")
    if np.sum(np.cross(V[F[:, 1]] - V[F[:, 0]], V[F[:, 2]] - V[F[:, 0]]), axis=0)[2] <= 0:
        raise ValueError("template: triangles are not counter-clockwise seen from +z")
    if T.min() < 0 or T.max() > 1:
        raise ValueError("template: UVs outside [0, 1]")
    key = np.sort(np.concatenate([F[:, [0, 1]], F[:, [1, 2]], F[:, [2, 0]]]), axis=1)
    _, cnt = np.unique(key, axis=0, return_counts=True)
    if cnt.max() > 2:
        raise ValueError("template: non-manifold edge")
    return dict(min_area_cm2=float(area3.min()), mean_area_cm2=float(area3.mean()),
                min_area_uv=float(area_uv.min()), boundary_edges=int(np.sum(cnt == 1)))


# ----------------------------------------------------------------------------------------------
# Fields on the template
# ----------------------------------------------------------------------------------------------
class Template:
    """Refined template: landmark vertices looked up by UV, normals N smoothed over 1.2 cm."""

    def __init__(self, V, T, F):
        self.V, self.T, self.F = V, T, F
        self.N = smooth_normals(V, vertex_normals(V, F), 1.2)
        self.centroid = V.mean(0)
        self.lm = {k: self.at_uv(*uv) for k, uv in UV.items()}

    def at_uv(self, u, v_image):
        """Template position of the vertex closest to (u, image v)."""
        d = (self.T[:, 0] - u) ** 2 + (self.T[:, 1] - (1 - v_image)) ** 2
        return self.V[int(np.argmin(d))].copy()


def mirror(p):
    """Mirror a point or direction across the mid-sagittal plane x = 0."""
    q = np.array(p, dtype=float)
    q[..., 0] *= -1
    return q


def rbf(P, c, sigma):
    """Gaussian radial basis function exp(-|P - c|^2 / (2 sigma^2)), sigma in cm."""
    return np.exp(-np.sum((P - c) ** 2, axis=1) / (2 * sigma * sigma))


def sym_rbf_disp(P, c, sigma, d):
    """Displacement d * rbf(c) on the right and mirror(d) * rbf(mirror(c)) on the left side."""
    return rbf(P, c, sigma)[:, None] * d + rbf(P, mirror(c), sigma)[:, None] * mirror(d)


def segment_weight(P, a, b, sigma):
    """Gaussian of the distance to segment a-b (cm), tapered to 0 towards both ends (sin^0.7)."""
    ab = b - a
    s = np.clip(((P - a) @ ab) / (ab @ ab), 0, 1)
    d2 = np.sum((P - (a + s[:, None] * ab)) ** 2, axis=1)
    return np.exp(-d2 / (2 * sigma * sigma)) * np.sin(np.pi * np.clip(s, 0.02, 0.98)) ** 0.7


def identity_displacement(tpl, rng):
    """Identity of one person: 12 smooth bumps along the normals plus a global axis scaling.

    Bump centres are random template vertices, sigma ~ U[1.2, 3.0] cm, amplitude 0.3 cm * N(0, 1)
    clipped to +-0.6 cm; each is mirrored to the other side with 70-100 % of its amplitude
    (faces are nearly, not exactly, symmetric; a pair overlapping at the midline is scaled so
    its peak stays at the amplitude); the sum is soft-limited to +-0.8 cm (0.8 tanh(f / 0.8)). Width, height and depth are scaled by
    independent factors in [0.95, 1.05] about the template centroid.
    """
    P, N = tpl.V, tpl.N
    field = np.zeros(len(P))
    for _ in range(12):
        c = P[rng.integers(len(P))]
        sigma = rng.uniform(1.2, 3.0)
        amp = float(np.clip(0.3 * rng.standard_normal(), -0.6, 0.6))
        r = rng.uniform(0.7, 1.0)
        overlap = 1 + r * math.exp(-(2 * c[0]) ** 2 / (2 * sigma * sigma))  # pair peak near the midline
        field += amp / overlap * (rbf(P, c, sigma) + r * rbf(P, mirror(c), sigma))
    field = 0.8 * np.tanh(field / 0.8)  # soft limit: stacked bumps stay within +-0.8 cm
    scale = rng.uniform(0.95, 1.05, size=3)
    return field[:, None] * N + (P - tpl.centroid) * (scale - 1)


def age_fields(tpl):
    """The per-vertex age displacement at t = 1 (age 85), sum of the symmetric effects below.

    - jowl sagging: rbf sigma 1.3 cm at the jowl (beside the mouth, above the jaw line), 0.8 cm
      down and 0.25 cm outward; plus 0.25 cm down over the whole lower face (sigma 2.5 cm).
    - upper-lid droop: rbf sigma 0.55 cm at the lid crease above each eye, 0.25 cm down.
    - nasolabial deepening: 0.35 cm inward (-normal, ~ -z there) along the nose wing -> beside
      the mouth corner line (sigma 0.3 cm), the cheek 0.6 cm lateral to it bulging 0.2 cm out
      (sigma 0.45 cm).
    - cheek hollowing: 0.3 cm inward below the cheekbones (sigma 1.0 cm).
    - nose tip droop and lengthening: 0.2 cm down and 0.08 cm forward (sigma 0.7 cm).
    - lip thinning: the vermilion contracts towards the mouth line by 30 % (about 0.15-0.2 cm
      at the vermilion border) and sinks 0.1 cm (window sigma 1.5 cm across, 0.6 cm vertically).
    - chin/neck softening: 0.3 cm down and 0.1 cm back under the chin (sigma 1.4 cm), 0.2 cm down
      along the jaw (sigma 1.5 cm).
    """
    P, N, lm = tpl.V, tpl.N, tpl.lm
    D = np.zeros_like(P)
    D += sym_rbf_disp(P, lm["jowl"], 1.3, np.array([-0.25, -0.8, 0.0]))
    lower = 0.5 * (lm["jowl"] + mirror(lm["jowl"]))  # mid-line between the jowls
    D += rbf(P, lower, 2.5)[:, None] * np.array([0, -0.25, 0])
    D += sym_rbf_disp(P, lm["upper_lid_crease"], 0.55, np.array([0, -0.25, 0]))
    # nasolabial groove and lateral bulge
    a, b = lm["nasolabial_top"], lm["nasolabial_bottom"]
    ta = tpl.at_uv(UV["nasolabial_top"][0] - 0.04, UV["nasolabial_top"][1] + 0.01)
    tb = tpl.at_uv(UV["nasolabial_bottom"][0] - 0.04, UV["nasolabial_bottom"][1])
    groove = segment_weight(P, a, b, 0.3) + segment_weight(P, mirror(a), mirror(b), 0.3)
    bulge = segment_weight(P, ta, tb, 0.45) + segment_weight(P, mirror(ta), mirror(tb), 0.45)
    D += (-0.35 * groove + 0.2 * bulge)[:, None] * N
    hollow = rbf(P, lm["cheek_hollow"], 1.0) + rbf(P, mirror(lm["cheek_hollow"]), 1.0)
    D += (-0.3 * hollow)[:, None] * N
    D += rbf(P, lm["nose_tip"], 0.7)[:, None] * np.array([0, -0.2, 0.08])
    # lips: vertical contraction towards the mouth line (through corners and centre)
    mc, cc = lm["mouth_corner"], lm["mouth_centre"]
    xr = abs(mc[0])
    ym = cc[1] + (mc[1] - cc[1]) * (P[:, 0] / xr) ** 2
    win = np.exp(-P[:, 0] ** 2 / (2 * 1.5 ** 2) - (P[:, 1] - ym) ** 2 / (2 * 0.6 ** 2)) * (P[:, 2] > cc[2] - 1.5)
    D[:, 1] += -0.3 * (P[:, 1] - ym) * win
    D[:, 2] += -0.1 * win
    under_chin = lm["chin"] + np.array([0, 0.3, -0.8])
    D += rbf(P, under_chin, 1.4)[:, None] * np.array([0, -0.3, -0.1])
    D += sym_rbf_disp(P, lm["jaw"], 1.5, np.array([0, -0.2, 0]))
    return D


def weight_field(tpl):
    """Fullness at 110 kg: 0.6 cm along the normals times a cheek (sigma 1.8 cm), jaw/jowl
    (sigma 1.6 cm) and submental (sigma 1.8 cm) field normalised to a maximum of 1."""
    P, lm = tpl.V, tpl.lm
    f = np.zeros(len(P))
    for c, s in ((lm["cheek_full"], 1.8), (lm["jowl"], 1.6), (lm["jaw"], 1.6)):
        f = np.maximum(f, rbf(P, c, s) + rbf(P, mirror(c), s))
    f = np.maximum(f, rbf(P, lm["chin"] + np.array([0, 0.4, -1.0]), 1.8))
    f /= f.max()
    return 0.6 * f[:, None] * tpl.N


# ----------------------------------------------------------------------------------------------
# Textures
# ----------------------------------------------------------------------------------------------
class TextureBase:
    """Per-pixel masks shared by every texture of size S (UV domain, row 0 = v 1)."""

    def __init__(self, tpl, S):
        self.S = S
        u = (np.arange(S, dtype=np.float32) + 0.5) / S
        self.U, self.Vimg = np.meshgrid(u, u)  # Vimg = image v (down)
        self.tpl = tpl
        self.k = S / 1024.0
        self.face = self.poly_mask(None, blur=0)
        self.lips = self.poly_mask(LIPS_OUTER, blur=3)
        self.eyes = np.maximum(self.poly_mask(EYE_R, blur=1.2), self.poly_mask(EYE_L, blur=1.2))
        self.brows = np.maximum(self.poly_mask(BROW_R, blur=5), self.poly_mask(BROW_L, blur=5))
        self.cheeks = self.sym_gauss(UV["cheek_rosy"], 0.065, 0.055)
        # under-eye band just below the lower lids, lids just above the eye openings
        lo = tuple(self.uvimg(145) + np.array([0.0, 0.03]))
        self.under_eye = self.sym_gauss(lo, 0.045, 0.02) * (1 - self.eyes)
        up = tuple(self.uvimg(159) + np.array([0.0, -0.02]))
        self.lids = self.sym_gauss(up, 0.05, 0.018) * (1 - self.eyes)
        self.eye_centres = [0.5 * (self.uvimg(159) + self.uvimg(145)), 0.5 * (self.uvimg(386) + self.uvimg(374))]
        self.iris_r = np.float32(0.65 * abs(self.uvimg(145)[1] - self.uvimg(159)[1]))
        # where age spots may appear: face area away from eyes, lips and brows
        self.spot_ok = (self.face * (1 - self.eyes) * (1 - self.lips) * (1 - self.brows)).astype(np.float32)
        self.spot_cdf = np.cumsum(self.spot_ok.ravel(), dtype=np.float64)
        self.spot_cdf /= self.spot_cdf[-1]
        # bounding boxes of the masks (work is done only there); per eye: box, mask, distance to centre
        self._crops = {}
        self.eye_crops = []
        for eye, c in zip((EYE_R, EYE_L), self.eye_centres):
            m = self.poly_mask(eye, blur=1.2)
            sl = self._box(m)
            d = np.sqrt((self.U[sl] - np.float32(c[0])) ** 2 + (self.Vimg[sl] - np.float32(c[1])) ** 2)
            self.eye_crops.append((sl, m[sl], d.astype(np.float32)))

    @staticmethod
    def _box(m, eps=1e-3):
        ys, xs = np.nonzero(m > eps)
        if len(ys) == 0:
            return (slice(0, 0), slice(0, 0))
        return (slice(ys.min(), ys.max() + 1), slice(xs.min(), xs.max() + 1))

    def crop(self, name):
        """(bounding-box slices, mask cropped to them) of the named mask."""
        if name not in self._crops:
            m = getattr(self, name)
            sl = self._box(m)
            self._crops[name] = (sl, np.ascontiguousarray(m[sl], dtype=np.float32))
        return self._crops[name]

    def uvimg(self, i):
        """(u, image v) of template vertex i."""
        t = self.tpl.T[i]
        return np.array([t[0], 1 - t[1]])

    def sym_gauss(self, c, su, sv):
        """Gaussian blob at (u, image v) c and its mirror u -> 1 - u."""
        g = np.zeros_like(self.U)
        for cu in (c[0], 1 - c[0]):
            g += np.exp(-((self.U - cu) ** 2) / (2 * su * su) - ((self.Vimg - c[1]) ** 2) / (2 * sv * sv))
        return np.minimum(g, 1).astype(np.float32)

    def poly_mask(self, idx, blur):
        """Filled polygon of template vertices (or all triangles if idx is None), blurred (px at 1024)."""
        S = self.S
        img = Image.new("L", (S, S), 0)
        dr = ImageDraw.Draw(img)
        if idx is None:
            T, F = self.tpl.T, self.tpl.F
            xy = np.stack([T[:, 0] * S, (1 - T[:, 1]) * S], 1)
            for f in F:
                dr.polygon([tuple(xy[j]) for j in f], fill=255)
        else:
            pts = [(self.tpl.T[i, 0] * S, (1 - self.tpl.T[i, 1]) * S) for i in idx]
            dr.polygon(pts, fill=255)
        m = np.asarray(img, dtype=np.float32) / 255
        if blur > 0:
            from scipy.ndimage import gaussian_filter
            m = gaussian_filter(m, blur * self.k)
        return m


MAX_SPOTS = 60


def smooth_noise(rng, S, cells):
    """Zero-mean, unit-std smooth noise: cells x cells Gaussian values upsampled bicubically to S x S."""
    g = rng.standard_normal((cells, cells)).astype(np.float32)
    img = Image.fromarray(g, mode="F").resize((S, S), Image.BICUBIC)
    n = np.asarray(img, dtype=np.float32)
    return (n - n.mean()) / max(float(n.std()), 1e-6)


def make_texture(base, age, rng):
    """One person's texture (uint8 S x S x 3) at the given age.

    Identity (fixed per person): base skin tone between light (0.93, 0.80, 0.70) and medium
    (0.72, 0.53, 0.40) RGB; rosiness of the cheeks (+0.05-0.10 red); lip colour; brow darkness
    (55-80 % cover, with hair-like streaks along the brow); eye colour; a low-frequency mottling pattern (std 1.5 % when young).
    Age, with t = t(a) (0 up to 25, 1 at 85):
      yellowing  +0.015 R, +0.005 G, -0.045 B times t; desaturation 30 % t towards the luminance;
      lips       redness x (1 - 0.55 t); brows thinner and greyer (cover x (1 - 0.25 t),
                 hair colour x (1 + 0.6 t)); cheeks less rosy (x (1 - 0.3 t));
      under-eye  darkening 4 % + 14 % t with a violet-brown tint;
      age spots  round(k 30 s^1.5) brown blobs, s = max(0, (a - 45) / 40), k ~ U[0.6, 1.4] per
                 person (about 1 at 50, 10 at 65, 30 at 85), drawn from a fixed per-person list
                 of 60 candidates so that spots accumulate with age; sigma 3-10 px at 1024
                 (0.45-1.5 mm; 1 px ~ 0.15 mm), contrast 8-20 % + 20 % s, only on skin (not eyes, lips, brows);
      pigmentation uneven low-frequency brown noise, std 1.5 % + 5 % t.
    """
    S = base.S
    t = age_weight(age)
    # identity draws first (same rng -> same person at every age), then the age-dependent ones
    iris = np.array([[0.35, 0.22, 0.12], [0.25, 0.35, 0.50], [0.30, 0.38, 0.22],
                     [0.20, 0.12, 0.07]][rng.integers(4)], np.float32)
    spot_k = rng.uniform(0.6, 1.4)
    spot_u = rng.uniform(size=MAX_SPOTS)
    spot_par = rng.uniform(size=(MAX_SPOTS, 4))
    s_light = rng.uniform()
    light, medium = np.array([0.93, 0.80, 0.70]), np.array([0.72, 0.53, 0.40])
    tone = light + (medium - light) * s_light + rng.normal(0, 0.012, 3)
    img = np.empty((S, S, 3), np.float32)
    img[:] = tone.astype(np.float32)
    # mottling / uneven pigmentation (brown direction: darker, less blue)
    brown = np.array([0.85, 0.70, 0.55], np.float32) - 1  # per-channel change towards brown
    pig = (0.015 + 0.05 * t) * (0.6 * smooth_noise(rng, S, 24) + 0.4 * smooth_noise(rng, S, 96))
    img *= 1 + 1.6 * pig[..., None] * brown
    # rosy cheeks
    rosy = rng.uniform(0.05, 0.10) * (1 - 0.3 * t)
    sl, m = base.crop("cheeks")
    img[sl] += (m * np.float32(rosy))[..., None] * np.array([1.0, -0.35, -0.25], np.float32)
    # eyelids slightly darker
    sl, m = base.crop("lids")
    img[sl] *= 1 - (np.float32(0.06) * m)[..., None]
    # under-eye circles
    sl, m = base.crop("under_eye")
    img[sl] *= 1 - (np.float32(0.04 + 0.14 * t) * m)[..., None] * np.array([0.9, 1.15, 0.85], np.float32)
    # brows
    hair = np.minimum(np.array([0.30, 0.22, 0.16], np.float32) * np.float32(rng.uniform(0.5, 1.2) * (1 + 0.6 * t)), 0.8)
    sl, m = base.crop("brows")
    h, w = m.shape
    # hair-like streaks: noise stretched along u (16 x finer across than along the brow)
    streak = np.asarray(Image.fromarray(rng.standard_normal((max(h // 3, 2), max(w // 48, 2))).astype(np.float32),
                                        mode="F").resize((w, h), Image.BILINEAR), dtype=np.float32)
    streak = np.clip(0.8 + 0.25 * streak, 0.3, 1.0)
    bd = (np.float32(rng.uniform(0.55, 0.8) * (1 - 0.25 * t)) * m * streak)[..., None]
    img[sl] = img[sl] * (1 - bd) + bd * hair
    # lips
    lipc = np.array([0.72, 0.33, 0.36], np.float32) * np.float32((0.9 + 0.2 * rng.uniform()) * (0.85 + 0.25 * (1 - s_light)))
    sl, m = base.crop("lips")
    lm = (np.float32(rng.uniform(0.55, 0.75) * (1 - 0.55 * t)) * m)[..., None]
    img[sl] = img[sl] * (1 - lm) + lm * (0.5 * lipc + 0.5 * img[sl] * np.array([0.95, 0.7, 0.75], np.float32))
    # age: yellowing + desaturation
    if t > 0:
        img += np.float32(t) * np.array([0.015, 0.005, -0.045], np.float32)
        lum = img @ np.array([0.299, 0.587, 0.114], np.float32)
        img += np.float32(0.3 * t) * (lum[..., None] - img)
    # age spots
    s = max(0.0, (age - 45.0) / 40.0)
    nspots = min(MAX_SPOTS, int(spot_k * 30 * s ** 1.5 + 0.5))
    if nspots:
        ok = base.spot_ok
        where = np.searchsorted(base.spot_cdf, spot_u[:nspots])
        spot_col = np.array([0.78, 0.62, 0.48], np.float32)
        for p, q in zip(where, spot_par[:nspots]):
            cy, cx = divmod(int(min(p, S * S - 1)), S)
            sig = (3 + 7 * q[0]) * base.k  # sigma 3-10 px at 1024 = 0.45-1.5 mm
            con = 0.08 + 0.12 * q[1] + 0.2 * s
            r = int(3 * sig) + 1
            y0, y1, x0, x1 = max(cy - r, 0), min(cy + r + 1, S), max(cx - r, 0), min(cx + r + 1, S)
            yy, xx = np.mgrid[y0:y1, x0:x1]
            sx, sy = sig * (0.7 + 0.6 * q[2]), sig * (0.7 + 0.6 * q[3])
            g = np.exp(-((xx - cx) ** 2) / (2 * sx * sx) - ((yy - cy) ** 2) / (2 * sy * sy)).astype(np.float32)
            g = np.minimum(1.0, 1.6 * g) * np.float32(con) * ok[y0:y1, x0:x1]
            img[y0:y1, x0:x1] *= 1 - g[..., None] * (1 - spot_col)
    # eyes: sclera, iris, pupil inside the eye openings
    sclera = np.array([0.88, 0.84, 0.80], np.float32) - np.float32(0.06 * t) * np.array([0, 0.3, 1.0], np.float32)
    for sl, m, d in base.eye_crops:
        eyeimg = np.empty(m.shape + (3,), np.float32)
        eyeimg[:] = sclera
        ir = np.clip((base.iris_r - d) * (S / 1.5) + 0.5, 0, 1)[..., None]
        pu = np.clip((0.42 * base.iris_r - d) * (S / 1.5) + 0.5, 0, 1)[..., None]
        eyeimg = eyeimg * (1 - ir) + ir * iris
        eyeimg = eyeimg * (1 - pu) + pu * np.float32(0.04)
        img[sl] = img[sl] * (1 - m[..., None]) + m[..., None] * eyeimg
    return (np.clip(img, 0, 1) * 255 + 0.5).astype(np.uint8)


def make_skin_detail(rng, S=256):
    """Periodic (tileable) 256 x 256 gray patch of fine skin detail, mean 128, std 12 gray levels.

    Two families of fine lines (band-pass noise stretched along +-40 degrees from horizontal,
    wavelength ~8 px, crests sharpened by |.|) cross-hatch; pores are ~450 small dark Gaussian
    dots (sigma 0.8-1.6 px) placed with wrap-around; plus faint isotropic grain. All filtering is
    done with FFTs, so the patch wraps seamlessly.
    """
    fy = np.fft.fftfreq(S)[:, None]
    fx = np.fft.fftfreq(S)[None, :]
    out = np.zeros((S, S))
    for ang in (np.deg2rad(40), np.deg2rad(-40)):
        # frequency component across the lines (perpendicular to direction ang)
        fa = -fx * np.sin(ang) + fy * np.cos(ang)
        fb = fx * np.cos(ang) + fy * np.sin(ang)
        H = np.exp(-((np.abs(fa) - 1 / 8.0) ** 2) / (2 * 0.02 ** 2)) * np.exp(-(fb ** 2) / (2 * 0.012 ** 2))
        n = np.real(np.fft.ifft2(np.fft.fft2(rng.standard_normal((S, S))) * H))
        n /= n.std()
        out -= np.maximum(0.0, -n) ** 1.5  # dark creases
    pores = np.zeros((S, S))
    yy, xx = np.mgrid[0:S, 0:S]
    for _ in range(450):
        cy, cx = rng.uniform(0, S, 2)
        sg = rng.uniform(0.8, 1.6)
        dy = (yy - cy + S / 2) % S - S / 2
        dx = (xx - cx + S / 2) % S - S / 2
        r = 4 * sg
        m = (np.abs(dy) < r) & (np.abs(dx) < r)
        pores[m] -= rng.uniform(0.6, 1.0) * np.exp(-(dx[m] ** 2 + dy[m] ** 2) / (2 * sg * sg))
    grain = np.real(np.fft.ifft2(np.fft.fft2(rng.standard_normal((S, S))) *
                                 np.exp(-(fx ** 2 + fy ** 2) / (2 * 0.15 ** 2))))
    grain /= grain.std()
    out = out / out.std() + 1.2 * pores / pores.std() + 0.35 * grain
    out = (out - out.mean()) / out.std() * 12 + 128
    return np.clip(np.round(out), 0, 255).astype(np.uint8)


# ----------------------------------------------------------------------------------------------
# Population
# ----------------------------------------------------------------------------------------------
TISSUE_CM = 0.6  # soft-tissue thickness of the bone-surface proxy


def person_shape(tpl, rng, age, weight, agefield, wfield):
    """x = template + identity + t(age) * age field + f(weight) * weight field, and the person's
    SYNTHETIC bone-surface proxy ("skull"): template - 0.6 cm * smoothed normal + identity. The
    identity is carried by the bone; age and weight change only the soft tissue over it, which is
    what face-from-skull (thesis 6.2) must infer. It is not a real skull shape."""
    ident = identity_displacement(tpl, rng)
    x = tpl.V + ident + age_weight(age) * agefield + weight_fullness(weight) * wfield
    bone = tpl.V - TISSUE_CM * tpl.N + ident
    return x, bone


def find_morphage(arg):
    """--morphage, else $MORPHAGE, else build/release/bin/morphage, else build/default/bin/morphage."""
    if arg:
        return arg
    if os.environ.get("MORPHAGE"):
        return os.environ["MORPHAGE"]
    for c in ("build/release/bin/morphage", "build/default/bin/morphage"):
        p = os.path.join(REPO, c)
        if os.path.isfile(p) and os.access(p, os.X_OK):
            return p
    return os.path.join(REPO, "build/release/bin/morphage")


def save_png(arr, path):
    Image.fromarray(arr).save(path, compress_level=3)


def main():
    ap = argparse.ArgumentParser(description="SYNTHETIC demo population (not measured data)")
    ap.add_argument("--out", required=True, help="population folder to write (replaced if present)")
    ap.add_argument("--faces", type=int, default=80)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--texture-size", type=int, default=1024)
    ap.add_argument("--morphage", default="", help="morphage binary for `wrinkles synth-curves`")
    ap.add_argument("--template", default=os.path.join(REPO, "tests/data/canonical_face.obj"))
    ap.add_argument("--quiet", action="store_true")
    a = ap.parse_args()
    if not (1 <= a.faces <= 1000):
        sys.exit(f"make_population: --faces must be in 1..1000, got {a.faces}")
    if not (16 <= a.texture_size <= 8192):
        sys.exit(f"make_population: --texture-size must be in 16..8192, got {a.texture_size}")
    if a.seed < 0:
        sys.exit(f"make_population: --seed must be >= 0, got {a.seed}")
    exe = find_morphage(a.morphage)
    if not (os.path.isfile(exe) and os.access(exe, os.X_OK)):
        sys.exit(f"make_population: morphage binary '{exe}' not found (needed for `wrinkles synth-curves`; "
                 "build it, or give --morphage PATH or MORPHAGE=PATH)")
    out = os.path.abspath(a.out)
    if os.path.exists(out) and not os.path.isdir(out):
        sys.exit(f"make_population: --out {out} exists and is not a folder")
    parent = os.path.dirname(out)
    os.makedirs(parent, exist_ok=True)
    log = (lambda *m: None) if a.quiet else (lambda *m: print("make_population:", *m, file=sys.stderr))
    t0 = time.time()

    V0, T0, F0 = read_obj(a.template)
    V, T, F = V0, T0, F0
    for _ in range(2):
        V, T, F = loop_subdivide(V, T, F)
    stats = check_template(V, T, F)
    tpl = Template(V, T, F)
    agefield, wfield = age_fields(tpl), weight_field(tpl)
    S = a.texture_size
    base = TextureBase(tpl, S)
    log(f"template {len(V)} vertices, {len(F)} triangles ({stats['boundary_edges']} boundary edges)")

    tmp = tempfile.mkdtemp(prefix="." + os.path.basename(out) + ".tmp-", dir=parent)
    try:
        os.makedirs(os.path.join(tmp, "meshes"))
        os.makedirs(os.path.join(tmp, "textures"))
        os.makedirs(os.path.join(tmp, "skulls"))
        header = ["SYNTHETIC: morphage demo population, not measured data (scripts/tools/make_population.py)",
                  "derived from the MediaPipe canonical face mesh (Copyright Google LLC, Apache-2.0, "
                  "see tests/data/LICENSES.md), refined by 2 steps of Loop subdivision",
                  "units: cm", "+y up, face looks down +z; per-vertex UVs with v up; triangles counter-clockwise"]
        with open(os.path.join(tmp, "template.obj"), "w") as fh:
            fh.write(obj_text(V, T, F, header))
        with open(os.path.join(tmp, "skull_template.obj"), "w") as fh:
            fh.write(obj_text(V - TISSUE_CM * tpl.N, T, F, header[:1] + ["bone-surface proxy template: template - 0.6 cm * normal"]
                              + header[1:]))
        ss = np.random.SeedSequence(a.seed)
        attr_rng = np.random.default_rng(ss.spawn(1)[0])
        ages = attr_rng.uniform(20, 85, a.faces)
        weights = attr_rng.uniform(50, 110, a.faces)
        faces = []
        for i in range(a.faces):
            pid = f"p{i:03d}"
            rng = np.random.default_rng([a.seed, 1, i])
            X, bone = person_shape(tpl, rng, ages[i], weights[i], agefield, wfield)
            with open(os.path.join(tmp, "skulls", pid + ".obj"), "w") as fh:
                fh.write(obj_text(bone, T, F, header[:1] + [f"bone-surface proxy of person {pid}"] + header[1:]))
            with open(os.path.join(tmp, "meshes", pid + ".obj"), "w") as fh:
                fh.write(obj_text(X, T, F, header[:1] + [f"person {pid}, age {ages[i]:.2f}, weight {weights[i]:.2f} kg"]
                                  + header[1:]))
            save_png(make_texture(base, ages[i], np.random.default_rng([a.seed, 2, i])),
                     os.path.join(tmp, "textures", pid + ".png"))
            faces.append({"id": pid, "mesh": f"meshes/{pid}.obj", "texture": f"textures/{pid}.png",
                          "skull": f"skulls/{pid}.obj"})
            if (i + 1) % 10 == 0:
                log(f"{i + 1}/{a.faces} faces ({time.time() - t0:.1f} s)")
        with open(os.path.join(tmp, "attributes.csv"), "w", newline="") as fh:
            w = csv.writer(fh, lineterminator="\n")
            w.writerow(["id", "age", "weight"])
            for i in range(a.faces):
                w.writerow([f"p{i:03d}", f"{ages[i]:.2f}", f"{weights[i]:.2f}"])
        # held-out demo person: same generators, another seed stream
        demo_rng = np.random.default_rng([a.seed, 3, 0])
        Xd, boned = person_shape(tpl, demo_rng, 30.0, 70.0, agefield, wfield)
        with open(os.path.join(tmp, "demo_skull.obj"), "w") as fh:
            fh.write(obj_text(boned, T, F, header[:1] + ["bone-surface proxy of the held-out demo person"] + header[1:]))
        with open(os.path.join(tmp, "demo_face.obj"), "w") as fh:
            fh.write(obj_text(Xd, T, F, header[:1] + ["held-out demo person (not in the population), age 30, weight 70 kg"]
                              + header[1:]))
        save_png(make_texture(base, 30.0, np.random.default_rng([a.seed, 4, 0])), os.path.join(tmp, "demo_face.png"))
        Image.fromarray(make_skin_detail(np.random.default_rng([a.seed, 5, 0])), mode="L").save(
            os.path.join(tmp, "skin_detail.png"))
        cmd = [exe, "--quiet", "wrinkles", "synth-curves", "--faces", str(a.faces), "--seed", str(a.seed),
               "--size", str(S), "--min-age", "20", "--max-age", "85", "--out", os.path.join(tmp, "curves.json")]
        r = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        if r.returncode != 0:
            raise RuntimeError(f"`{' '.join(cmd)}` failed (exit {r.returncode}): {r.stderr.strip()}")
        meta = {
            "synthetic": True,
            "generator": f"scripts/tools/make_population.py --faces {a.faces} --seed {a.seed} "
                         f"--texture-size {S}: not measured data",
            "seed": a.seed, "template": "template.obj", "skull_template": "skull_template.obj", "texture_size": S,
            "attributes": "attributes.csv", "curves": "curves.json", "skin_detail": "skin_detail.png",
            "faces": faces,
            "demo_face": {"mesh": "demo_face.obj", "texture": "demo_face.png", "skull": "demo_skull.obj", "age": 30,
                          "weight": 70},
        }
        with open(os.path.join(tmp, "population.json"), "w") as fh:
            json.dump(meta, fh, indent=1)
            fh.write("\n")
        # swap into place
        old = None
        if os.path.exists(out):
            old = tempfile.mkdtemp(prefix="." + os.path.basename(out) + ".old-", dir=parent)
            os.rename(out, os.path.join(old, "x"))
        umask = os.umask(0); os.umask(umask)
        os.chmod(tmp, 0o777 & ~umask)  # mkdtemp makes it 0700
        os.rename(tmp, out)
        if old:
            shutil.rmtree(old)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    log(f"wrote {a.faces} faces + demo face to {out} in {time.time() - t0:.1f} s")


if __name__ == "__main__":
    main()
