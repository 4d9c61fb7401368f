#!/usr/bin/env python3
"""Fit the geometric IR model of yaks-rs (src/sim/sensor/geometric.rs): the Khepera I curve
to the Evorobot real-Khepera wall table, the Khepera II curve to the RoadNarrows Khepera II
calibration, and print the constants that geometric.rs commits.

Usage:
    python3 tools/fit-ir.py [SAMPLES_DIR]

SAMPLES_DIR holds khepera-wall.sample and khepera-cylinder.sample; default: env
YAKS_EVOROBOT_SAMPLES, else ../shared/worlds-upstream/evorobot-samples next to the repo.
Needs Python 3 and numpy. Deterministic: same tables, same output. Takes about 15 s.

What it does
------------
1. Reads the wall table (8 sensors x 180 orientations x 20 distances, activations 0..1,
   raw = round(v * 1023)). Row k <-> gap 5 + 2k mm between body edge and wall; orientation
   i <-> wall at 2i degrees CLOCKWISE from the heading (read from the data; src/sim/sensor/sampled.rs).
2. Rebuilds the same situations analytically: a Khepera II body (radius 35 mm, sensors on
   the edge, layout of src/sim/body.rs) in front of an infinite straight wall, each sensor
   casting RAYS rays over +-CONE_HALF_ANGLE_DEG, ray/wall distance d and incidence cosine.
3. The model (the same formula as geometric.rs):
       per ray j:  s_j = w_j * cos(incidence) * A * (1/max(d, 1)^2 - 1/RANGE^2)   (d < RANGE)
       w_j = exp(-(alpha_j / SIGMA)^2 / 2), normalised to sum 1
       raw = clamp(sum_j s_j - B, 0, 1023), rounded
   i.e. inverse-square fall-off of the reflected light with Lambert's cosine, a
   Gaussian emission/reception lobe, tapered to exactly 0 at RANGE (so nothing jumps when
   a ray leaves the range), minus a detection threshold B (the real sensor reads its noise
   floor well before 1/d^2 would), clipped at the 10-bit ceiling.
   Fixed by choice (the fit is flat in them, see the report): RAYS = 5, half-angle 60
   degrees, RANGE = 50 mm. Fitted: SIGMA, A, B, by Nelder-Mead on the mean absolute error
   over all 8 x 180 x 20 table cells, several starts.
4. Optional per-sensor gains (the individual sensors of the recorded robot differ by a
   factor of about 3): with the shape fixed, one multiplier per sensor, by 1-D search.
5. Prints the constants, the MAE (overall and per sensor), the facing curves, the
   RoadNarrows sanity check and the cylinder table check.
6. The Khepera II curve: the RoadNarrows white-paper table (rnr-sdk, KheCmdBase.py)
   less its far-field floor (80 raw at 100 mm, which RoadNarrows treats as no object), plus
   saturation below 8 mm, a sensor squarely facing a wall at distance d. The response gets
   a distance offset d0 (the table falls off more slowly than 1/d^2):
       s_j = w_j * cos * A * (1/(max(D, 1) + d0)^2 - 1/(RANGE + d0)^2),   D = d / cos
   sigma and the cone are the Khepera I fit's (this table has no turned-away readings);
   A, B >= 0 and d0 >= 0 are fitted by Nelder-Mead on the MAE over the 12 points, for a few
   ranges; RANGE = 120 mm is the shortest whose fit leaves no reading beyond the range.
"""

import os
import sys

import numpy as np

RAYS = 5
CONE_HALF_ANGLE_DEG = 60.0
RANGE_MM = 50.0
BODY_RADIUS_MM = 27.5  # Khepera I, the robot that recorded the Evorobot table
K2_RANGES_MM = (80.0, 100.0, 120.0, 150.0)
K2_RANGE_MM = 120.0
RN_FLOOR = 80.0
# (bearing of the mounting point, facing), degrees CCW from forward: src/sim/body.rs.
LAYOUT_DEG = [(67.56, 90.0), (44.19, 45.0), (12.65, 0.0), (-12.65, 0.0),
              (-44.19, -45.0), (-67.56, -90.0), (-157.56, 180.0), (157.56, 180.0)]
ROADNARROWS = [(10, 1000), (20, 450), (30, 275), (40, 190), (50, 150), (60, 125),
               (70, 110), (80, 100), (90, 90), (100, 80)]


def load(path):
    toks = open(path).read().split()
    ns, na, nd, first, step = map(int, toks[:5])
    assert (ns, na, nd, first, step) == (8, 180, 20, 5, 2), path
    t, i = np.zeros((nd, na, ns)), 5
    for k in range(nd):
        assert toks[i] == "TURN" and int(toks[i + 1]) == k, (path, k)
        i += 2
        t[k] = np.array(list(map(float, toks[i:i + na * ns]))).reshape(na, ns)
        i += na * ns
    assert toks[i] == "END", path
    return np.rint(t * 1023)


BETA = np.radians([b for b, _ in LAYOUT_DEG])
PHI = np.radians([f for _, f in LAYOUT_DEG])
GAPS = 5.0 + 2.0 * np.arange(20)
PSI = -np.radians(2.0 * np.arange(180))  # clockwise bearing -> CCW angle
ALPHA = np.radians(np.linspace(-CONE_HALF_ANGLE_DEG, CONE_HALF_ANGLE_DEG, RAYS))


def wall_rays(radius):
    """Ray distances and incidence cosines, (20 rows, 180 orientations, 8 sensors, RAYS)."""
    px, py = radius * np.cos(BETA), radius * np.sin(BETA)
    pm = px[None, :] * np.cos(PSI)[:, None] + py[None, :] * np.sin(PSI)[:, None]
    h = radius + GAPS[:, None, None] - pm[None]  # sensor-to-wall perpendicular distance
    c = np.cos(PHI[None, :, None] + ALPHA[None, None, :] - PSI[:, None, None])[None]
    c = np.broadcast_to(c, h.shape + (RAYS,))
    d = h[..., None] / np.where(c > 1e-9, c, 1.0)
    hit = (c > 1e-9) & (d < RANGE_MM)
    return np.where(hit, d, np.inf), np.where(hit, c, 0.0)


def cylinder_rays(radius, rc):
    """The same for a post of radius rc whose surface is at the row's gap."""
    px, py = radius * np.cos(BETA), radius * np.sin(BETA)
    dist = radius + GAPS + rc
    cx = dist[:, None] * np.cos(PSI)[None, :]
    cy = dist[:, None] * np.sin(PSI)[None, :]
    ang = PHI[:, None] + ALPHA[None, :]
    vx, vy = np.cos(ang), np.sin(ang)
    ox, oy = cx[..., None] - px, cy[..., None] - py
    t = ox[..., None] * vx + oy[..., None] * vy
    disc = rc * rc - ((ox ** 2 + oy ** 2)[..., None] - t ** 2)
    ok = (disc >= 0) & (t > 0)
    d = t - np.sqrt(np.where(ok, disc, 0.0))
    ok &= (d >= 0) & (d < RANGE_MM)
    hx = px[:, None] + d * vx - cx[..., None, None]
    hy = py[:, None] + d * vy - cy[..., None, None]
    cosi = -(hx * vx + hy * vy) / rc
    return np.where(ok, d, np.inf), np.where(ok, cosi, 0.0)


def weights(sigma_deg):
    w = np.exp(-0.5 * (np.degrees(ALPHA) / sigma_deg) ** 2)
    return w / w.sum()


def signal(params, rays):
    """sum_j s_j - B, before clipping: (20, 180, 8)."""
    sigma, a, b = params
    d, c = rays
    f = a * np.maximum(1.0 / np.maximum(d, 1.0) ** 2 - 1.0 / RANGE_MM ** 2, 0.0)
    return (weights(sigma) * c * np.where(np.isfinite(d), f, 0.0)).sum(-1) - b


def raw(params, rays, gains=None):
    s = signal(params, rays)
    if gains is not None:
        # A gain scales the light, so it scales the signal before the threshold.
        s = (s + params[2]) * gains - params[2]
    return np.rint(np.clip(s, 0.0, 1023.0))


def nelder_mead(f, x0, step, iters=4000):
    pts = [np.array(x0, float)] + [np.array(x0, float) + np.eye(len(x0))[i] * step[i]
                                   for i in range(len(x0))]
    vals = [f(p) for p in pts]
    for it in range(iters):
        order = np.argsort(vals)
        pts, vals = [pts[i] for i in order], [vals[i] for i in order]
        if it > 200 and vals[-1] - vals[0] < 1e-7 * (1 + abs(vals[0])):
            break
        cen = np.mean(pts[:-1], axis=0)
        xr = cen + (cen - pts[-1])
        fr = f(xr)
        if fr < vals[0]:
            xe = cen + 2 * (cen - pts[-1])
            fe = f(xe)
            pts[-1], vals[-1] = (xe, fe) if fe < fr else (xr, fr)
        elif fr < vals[-2]:
            pts[-1], vals[-1] = xr, fr
        else:
            xc = cen + 0.5 * (pts[-1] - cen)
            fc = f(xc)
            if fc < vals[-1]:
                pts[-1], vals[-1] = xc, fc
            else:
                for i in range(1, len(pts)):
                    pts[i] = pts[0] + 0.5 * (pts[i] - pts[0])
                    vals[i] = f(pts[i])
    i = int(np.argmin(vals))
    return pts[i], vals[i]


def main():
    here = os.path.dirname(os.path.abspath(__file__))
    default = os.path.join(here, "..", "..", "shared", "worlds-upstream", "evorobot-samples")
    folder = sys.argv[1] if len(sys.argv) > 1 else os.environ.get("YAKS_EVOROBOT_SAMPLES", default)
    wall = load(os.path.join(folder, "khepera-wall.sample"))
    cyl = load(os.path.join(folder, "khepera-cylinder.sample"))
    rays = wall_rays(BODY_RADIUS_MM)

    def mae(x):
        if x[0] <= 1.0:
            return 1e9
        return np.abs(raw(x, rays) - wall).mean()

    best = None
    for start in ([30.0, 8e5, 300.0], [45.0, 1e6, 200.0], [70.0, 1.2e6, 400.0]):
        x, v = nelder_mead(mae, start, [10.0, 2e5, 100.0])
        x, v = nelder_mead(mae, x, [3.0, 5e4, 30.0])
        if best is None or v < best[1]:
            best = (x, v)
    x, v = best
    sigma, a, b = x
    model = raw(x, rays)
    per_sensor = np.abs(model - wall).mean(axis=(0, 1))
    print(f"rays {RAYS}, cone +-{CONE_HALF_ANGLE_DEG} deg, range {RANGE_MM} mm, body radius {BODY_RADIUS_MM} mm")
    print(f"WEIGHT_SIGMA_DEG = {sigma:.2f}")
    print(f"GAIN_RAW_MM2     = {a:.0f}")
    print(f"THRESHOLD_RAW    = {b:.1f}")
    print("ray weights      =", np.round(weights(sigma), 4))
    print(f"MAE vs wall table: {v:.3f} raw; per sensor {np.round(per_sensor, 1)}")
    print(f"  (zero model: {wall.mean():.2f}; "
          f"{np.abs(raw(x, wall_rays(35.0)) - wall).mean():.3f} on a Khepera II body 35 mm)")

    # Facing curves: each sensor at the orientation its axis faces, then the mean.
    face = [135, 158, 0, 0, 22, 45, 90, 90]
    print("gap mm         " + " ".join(f"{g:4.0f}" for g in GAPS))
    t_mean = np.mean([wall[:, face[s], s] for s in range(8)], axis=0)
    m_mean = np.mean([model[:, face[s], s] for s in range(8)], axis=0)
    print("table, mean    " + " ".join(f"{q:4.0f}" for q in t_mean))
    print("model, mean    " + " ".join(f"{q:4.0f}" for q in m_mean))
    print(f"facing: max |model - table mean| = {np.abs(m_mean - t_mean).max():.0f}, "
          f"mean {np.abs(m_mean - t_mean).mean():.1f}")

    # RoadNarrows (Khepera II, distance reference not stated, noise floor ~80-100):
    # compare the shape, the sensor facing a wall at distance d from the sensor.
    d_rn = np.array([p[0] for p in ROADNARROWS], float)
    w = weights(sigma)
    c = np.cos(ALPHA)
    dd = d_rn[:, None] / c[None, :]
    f = a * np.maximum(1.0 / dd ** 2 - 1.0 / RANGE_MM ** 2, 0.0)
    m_rn = np.clip((w * c * np.where(dd < RANGE_MM, f, 0)).sum(-1) - b, 0, 1023)
    print("RoadNarrows d  " + " ".join(f"{q:4.0f}" for q in d_rn))
    print("RoadNarrows    " + " ".join(f"{p[1]:4d}" for p in ROADNARROWS))
    print("model (facing) " + " ".join(f"{q:4.0f}" for q in m_rn))

    # Cylinder table with the wall distance convention, for a few post radii (unknown).
    for rc in (15.0, 20.0, 25.0):
        m = raw(x, cylinder_rays(BODY_RADIUS_MM, rc))
        print(f"cylinder table, post radius {rc:.0f} mm: MAE {np.abs(m - cyl).mean():.2f} "
              f"(zero model {cyl.mean():.2f})")

    # Per-sensor gains of the recorded robot, shape fixed.
    gains = np.ones(8)
    grid = np.exp(np.linspace(np.log(0.3), np.log(3.0), 461))
    for s in range(8):
        sig = signal(x, rays)[..., s] + b
        errs = [np.abs(np.rint(np.clip(sig * g - b, 0, 1023)) - wall[..., s]).mean() for g in grid]
        gains[s] = grid[int(np.argmin(errs))]
    mg = raw(x, rays, gains)
    print("EVOROBOT_UNIT_GAINS =", np.round(gains, 3))
    print(f"MAE with per-sensor gains: {np.abs(mg - wall).mean():.3f}; per sensor "
          f"{np.round(np.abs(mg - wall).mean(axis=(0, 1)), 1)}")

    far = wall[16:].ravel()
    print(f"table beyond 37 mm: mean {far.mean():.2f}, zeros {np.mean(far == 0) * 100:.0f} %, "
          f"99th percentile {np.percentile(far, 99):.0f}")

    fit_khepera2(sigma)


def k2_readings(params, range_mm, d, sigma):
    """The Khepera II curve, a sensor squarely facing a wall at distances d (mm)."""
    a, b, d0 = params
    c = np.cos(ALPHA)
    dd = d[:, None] / c[None, :]
    f = a * np.maximum(1.0 / (np.maximum(dd, 1.0) + d0) ** 2 - 1.0 / (range_mm + d0) ** 2, 0.0)
    s = (weights(sigma) * c * np.where(dd < range_mm, f, 0.0)).sum(-1) - b
    return np.rint(np.clip(s, 0.0, 1023.0))


def fit_khepera2(sigma):
    d = np.array([5.0, 7.5] + [p[0] for p in ROADNARROWS], float)
    t = np.array([1023.0, 1023.0] + [max(p[1] - RN_FLOOR, 0.0) for p in ROADNARROWS])
    print()
    print(f"Khepera II: RoadNarrows less its floor {RN_FLOOR:.0f} raw, sigma {sigma:.2f} deg (the Khepera I fit's)")
    print("distance mm    " + " ".join(f"{q:5.1f}" for q in d))
    print("target         " + " ".join(f"{q:5.0f}" for q in t))
    for range_mm in K2_RANGES_MM:
        def mae(x):
            if min(x) < 0.0:
                return 1e9
            return np.abs(k2_readings(x, range_mm, d, sigma) - t).mean()
        best = None
        for start in ([1e6, 100.0, 5.0], [3e5, 10.0, 10.0], [1e5, 0.0, 2.0], [5e5, 50.0, 15.0]):
            x, v = nelder_mead(mae, start, [2e5, 30.0, 3.0])
            x, v = nelder_mead(mae, x, [5e4, 10.0, 1.0])
            if best is None or v < best[1]:
                best = (x, v)
        x, v = best
        m = k2_readings(x, range_mm, d, sigma)
        far = k2_readings(x, range_mm, np.array([110.0, 130.0, 150.0]), sigma)
        mark = "  <- committed" if range_mm == K2_RANGE_MM else ""
        print(f"range {range_mm:5.0f}: A {x[0]:.0f}, B {x[1]:.2f}, d0 {x[2]:.2f}: MAE {v:.2f}, "
              f"worst {np.abs(m - t).max():.0f}{mark}")
        print("  model        " + " ".join(f"{q:5.0f}" for q in m) + f"   at 110/130/150 mm: {far}")


if __name__ == "__main__":
    main()
