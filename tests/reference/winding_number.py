"""Inside test by the generalised winding number (Jacobson, Kavan, Sorkine-Hornung 2013), numpy.

w(p) = sum over faces of the solid angle the face subtends at p, over 4 pi; the solid angle of a
triangle (a, b, c) seen from the origin is 2 atan2(a . (b x c), |a||b||c| + (a.b)|c| + (b.c)|a| +
(c.a)|b|) (Van Oosterom and Strackee 1983). |w| > 1/2 means inside. Used as a sign reference that
shares nothing with the C++ ray-parity code.
"""
import numpy as np


def winding_numbers(vertices, faces, points, chunk=16):
    v = np.asarray(vertices, np.float64)
    tri = v[np.asarray(faces)]  # (F, 3, 3)
    out = np.empty(len(points))
    for s in range(0, len(points), chunk):
        p = np.asarray(points[s:s + chunk], np.float64)[:, None, None, :]  # (P, 1, 1, 3)
        r = tri[None] - p  # (P, F, 3, 3)
        a, b, c = r[:, :, 0], r[:, :, 1], r[:, :, 2]
        la, lb, lc = (np.linalg.norm(x, axis=-1) for x in (a, b, c))
        num = np.einsum("pfi,pfi->pf", a, np.cross(b, c))
        den = la * lb * lc + np.einsum("pfi,pfi->pf", a, b) * lc + np.einsum("pfi,pfi->pf", b, c) * la \
            + np.einsum("pfi,pfi->pf", c, a) * lb
        out[s:s + chunk] = (2.0 * np.arctan2(num, den)).sum(axis=1) / (4.0 * np.pi)
    return out


def inside(vertices, faces, points):
    return np.abs(winding_numbers(vertices, faces, points)) > 0.5
