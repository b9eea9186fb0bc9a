"""Multi-view geometry of eq. 2 (report III-C), vectorised over n features seen in k views.

The homogeneous linear system of each feature's viewing rays, the parallax between its rays
and its reprojection error; :mod:`seahelm.perception.triangulation` solves and checks.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

__all__ = ["linear_system", "ray_parallax", "reprojection_error"]

FloatArray = NDArray[np.float64]
BoolArray = NDArray[np.bool_]


def linear_system(
    px: FloatArray, obs: BoolArray, R: FloatArray, Cc: FloatArray, Km: FloatArray
) -> tuple[FloatArray, FloatArray]:
    """Eq. 2 of every feature as A theta = 0, theta = [p, lambda_1..k, 1] (n, 3k, 4 + k), and
    the viewing rays d (n, k, 3), with the camera centres ``Cc`` about each feature's origin."""
    n, k = px.shape[0], px.shape[1]
    s = np.concatenate([np.where(obs[..., None], px, 0.0), np.ones((n, k, 1))], axis=2)
    rays_cam = s @ np.linalg.inv(Km).T  # K^-1 s, third component 1
    d = np.einsum("kij,nkj->nki", R, rays_cam)  # d_j = R_C(t_j) K^-1 s(t_j)
    d = np.where(obs[..., None], d, 0.0)

    A = np.zeros((n, k, 3, 4 + k))
    A[:, :, :, 0:3] = -np.eye(3)
    idx = np.arange(k)
    A[:, idx, :, 3 + idx] = d.transpose(1, 0, 2)  # (k, n, 3) block for lambda_j
    A[:, :, :, 3 + k] = Cc
    miss_n, miss_k = np.nonzero(~obs)
    A[miss_n, miss_k] = 0.0
    # an unseen view becomes the row c lambda_j = 0, with c above every singular value of the
    # rest of A, so that it leaves the smallest singular vector alone
    c = 1.0 + np.sqrt(np.einsum("nkij,nkij->n", A, A))
    A[miss_n, miss_k, 0, 3 + miss_k] = c[miss_n]
    A = A.reshape(n, 3 * k, 4 + k)
    return A, d


def ray_parallax(d: FloatArray, obs: BoolArray) -> FloatArray:
    """Per feature, the largest angle between two of its viewing rays."""
    norms = np.linalg.norm(d, axis=2, keepdims=True)
    u = d / np.where(norms > 0.0, norms, 1.0)
    cos = np.einsum("nki,nli->nkl", u, u)
    both = obs[:, :, None] & obs[:, None, :]
    cos = np.where(both, cos, 1.0)
    parallax = np.arccos(np.clip(cos.min(axis=(1, 2)), -1.0, 1.0))

    return np.asarray(parallax, dtype=np.float64)


def reprojection_error(
    point: FloatArray,
    px: FloatArray,
    obs: BoolArray,
    finite: BoolArray,
    R: FloatArray,
    C: FloatArray,
    Km: FloatArray,
) -> FloatArray:
    """Per feature, the largest reprojection error over its views (inf when it has none)."""
    cam = np.einsum("kji,nkj->nki", R, point[:, None, :] - C[None])  # R_WC^T (p - x_C)
    hom = cam @ Km.T
    with np.errstate(divide="ignore", invalid="ignore"):
        proj = hom[..., :2] / hom[..., 2:3]
    err = np.linalg.norm(proj - px, axis=2)
    err = np.where(obs, err, 0.0)
    reproj = np.where(finite, err.max(axis=1), np.nan)
    reproj = np.where(np.isfinite(reproj), reproj, np.inf)
    return np.asarray(reproj, dtype=np.float64)
