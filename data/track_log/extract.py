"""Copy the validation channels of the Stanford track log and print the facts in PROVENANCE.md.

    .venv/bin/python data/track_log/extract.py [ORIGINAL.csv.gz]     # write track_log.csv.gz
    .venv/bin/python data/track_log/extract.py --analyse-only         # facts from the copy

The original (default /work/shared/data/stanford-250lm/track_log.csv.gz, not part of the repo) is
read as text; for every line the fields of the kept columns are written out as they are (no
parsing, no reformatting), in the original order, joined by "," and ended by "\\n".  The output is
gzip-compressed with a zero timestamp and no file name, so that re-running gives the same bytes
(for a given zlib).  The SHA-256 of the *uncompressed* copy is recorded in PROVENANCE.md and
checked by tests/test_generator_sweep.py; it does not depend on the compressor.

The analysis uses only the copied columns: lap structure (heading from the integrated yaw rate,
distance from vx/cos(beta), each lap matched to the start of the log by correlating the yaw-rate
profile over distance), speed range, single-sample spikes of delta, held samples, and where the
power of delta, yawRate and ayCG lies in frequency (Welch).
"""

from __future__ import annotations

import argparse
import gzip
import hashlib
import io
import sys
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
ORIGINAL = Path("/work/shared/data/stanford-250lm/track_log.csv.gz")
ORIGINAL_SHA256 = "cbbafc7a4b26e2bc85f5e30e4ab83a7a180cea0189922b79fdad842344f046f5"  # the .csv.gz as received
KEEP = ("t", "delta", "yawRate", "ayCG", "vx", "beta_true")
OUT = HERE / "track_log.csv.gz"


def select_columns(text: str, keep=KEEP) -> str:
    """The kept columns of a comma-separated text, fields copied verbatim."""
    lines = text.splitlines()
    header = lines[0].split(",")
    idx = [header.index(k) for k in keep]
    out = []
    for line in lines:
        f = line.split(",")
        if len(f) != len(header):
            raise ValueError(f"bad line: {line!r}")
        out.append(",".join(f[i] for i in idx))
    return "\n".join(out) + "\n"


def write_gzip(path: Path, data: bytes) -> None:
    buf = io.BytesIO()
    with gzip.GzipFile(filename="", mode="wb", fileobj=buf, compresslevel=9, mtime=0) as g:
        g.write(data)
    path.write_bytes(buf.getvalue())


def load(path: Path = OUT) -> dict[str, np.ndarray]:
    import pandas as pd

    df = pd.read_csv(path)
    return {c: df[c].to_numpy(dtype=float) for c in df.columns}


def laps(d: dict[str, np.ndarray], lap_guess_m: float = 3100.0, window_m: float = 800.0, search_m: float = 200.0):
    """Times at which the car is back where the log starts, found by matching the yaw-rate profile.

    Distance s = integral of vx/cos(beta) dt; the yaw-rate profile over the first ``window_m`` of
    the log is correlated with the profile near k * lap_guess_m (+-search_m, 0.5 m steps); the best
    match gives the distance, hence the time, at which lap k+1 starts.  Returns the boundaries
    [t0, t1, ...] and, per boundary, (correlation, heading turns from the integrated yaw rate).
    """
    from scipy.integrate import cumulative_trapezoid

    t, r = d["t"], d["yawRate"]
    speed = d["vx"] / np.cos(d["beta_true"])
    s = cumulative_trapezoid(speed, t, initial=0.0)
    psi = cumulative_trapezoid(r, t, initial=0.0)
    ds = 0.5
    sg = np.arange(0.0, s[-1], ds)
    rg = np.interp(sg, s, r)
    w = int(window_m / ds)
    ref = rg[:w] - rg[:w].mean()
    ref /= np.linalg.norm(ref)
    bounds, info = [float(t[0])], [(1.0, 0.0)]
    k = 1
    while (k * lap_guess_m + search_m + window_m) / ds < len(rg):
        best = (-2.0, 0)
        c0 = int(round(k * lap_guess_m / ds))
        for i in range(c0 - int(search_m / ds), c0 + int(search_m / ds) + 1):
            seg = rg[i : i + w] - rg[i : i + w].mean()
            cc = float(np.dot(seg, ref) / np.linalg.norm(seg))
            if cc > best[0]:
                best = (cc, i)
        tk = float(np.interp(sg[best[1]], s, t))
        bounds.append(tk)
        info.append((best[0], float(np.interp(tk, t, psi)) / (2 * np.pi)))
        k += 1
    return bounds, info, s, psi


def power_quantiles(x: np.ndarray, fs: float = 100.0, q=(0.5, 0.9, 0.95, 0.99), nperseg: int = 8192):
    """Frequencies below which the fractions q of the power (mean removed, Welch, Hann window,
    50 % overlap) lie, interpolated linearly in the cumulative power; and the fractions above
    0.5, 1 and 2 Hz."""
    from scipy.signal import welch

    f, p = welch(x, fs=fs, nperseg=nperseg, detrend="constant")
    c = np.cumsum(p) / np.sum(p)
    above = {fx: float(1.0 - c[np.searchsorted(f, fx)]) for fx in (0.5, 1.0, 2.0)}
    return [float(np.interp(v, c, f)) for v in q], above, float(f[1])


def spikes(x: np.ndarray, threshold: float) -> np.ndarray:
    """Indices of single samples that differ from the mean of their neighbours by > threshold."""
    dev = np.abs(x[1:-1] - 0.5 * (x[:-2] + x[2:]))
    cand = np.flatnonzero(dev > threshold) + 1
    # a spike is larger than both neighbours' deviations (keeps the centre of each triple)
    return np.array([i for i in cand if dev[i - 1] >= dev[i - 2] and (i >= len(dev) or dev[i - 1] >= dev[i])], int)


def analyse(d: dict[str, np.ndarray]) -> None:
    t, vx = d["t"], d["vx"]
    print(f"samples {len(t)}, t {t[0]:.2f} ... {t[-1]:.2f} s, steps {np.unique(np.round(np.diff(t), 6))} s")
    b, info, s, psi = laps(d)
    print(f"distance {s[-1]:.0f} m, heading change {psi[-1] / (2 * np.pi):+.3f} turns (negative: clockwise)")
    print("lap | start s | end s | duration s | distance m | vx min-max m/s | vx mean | match corr | "
          "heading turns at end")
    for k in range(len(b) - 1):
        m = (t >= b[k]) & (t < b[k + 1])
        print(
            f"{k + 1} | {b[k]:.2f} | {b[k + 1]:.2f} | {b[k + 1] - b[k]:.2f}"
            f" | {np.interp(b[k + 1], t, s) - np.interp(b[k], t, s):.0f}"
            f" | {vx[m].min():.1f}-{vx[m].max():.1f} | {vx[m].mean():.1f}"
            f" | {info[k + 1][0]:.3f} | {info[k + 1][1]:+.4f}"
        )
    m = t >= b[-1]
    print(
        f"partial | {b[-1]:.2f} | {t[-1]:.2f} | {t[-1] - b[-1]:.2f} | {s[-1] - np.interp(b[-1], t, s):.0f}"
        f" | {vx[m].min():.1f}-{vx[m].max():.1f} | {vx[m].mean():.1f}"
    )
    for k in range(len(b)):
        m = (t >= b[k]) & (t < (b[k + 1] if k + 1 < len(b) else np.inf))
        j = np.flatnonzero(m)[np.argmax(vx[m])]
        print(f"  top speed of lap {k + 1}: {vx[j]:.1f} m/s at t = {t[j]:.2f} s")
    pct = np.percentile(vx, [1, 5, 50, 95, 99])
    print(f"vx {vx.min():.2f} ... {vx.max():.2f} m/s, percentiles 1/5/50/95/99: {np.round(pct, 1)}")
    print(f"delta {d['delta'].min():.4f} ... {d['delta'].max():.4f} rad, mean {d['delta'].mean():.5f}")
    sp = spikes(d["delta"], 0.03)
    print("delta single-sample spikes (> 0.03 rad):", [(round(float(t[i]), 2), float(d["delta"][i])) for i in sp])
    delta_clean = d["delta"].copy()
    delta_clean[sp] = 0.5 * (delta_clean[sp - 1] + delta_clean[sp + 1])
    print(f"delta without spikes: {delta_clean.min():.4f} ... {delta_clean.max():.4f} rad")
    for name in ("delta", "yawRate", "ayCG", "vx", "beta_true"):
        x = d[name]
        print(f"{name}: samples equal to the previous one: {np.mean(x[1:] == x[:-1]) * 100:.1f} %")
    for name, x in (("delta", d["delta"]), ("delta, spikes removed", delta_clean), ("yawRate", d["yawRate"]),
                    ("ayCG", d["ayCG"])):
        q, above, df = power_quantiles(x)
        print(
            f"power of {name}: 50/90/95/99 % below {q[0]:.3f}/{q[1]:.3f}/{q[2]:.3f}/{q[3]:.3f} Hz; "
            f"above 0.5/1/2 Hz: {above[0.5] * 100:.2f}/{above[1.0] * 100:.2f}/{above[2.0] * 100:.2f} % "
            f"(resolution {df:.4f} Hz)"
        )
    for k in range(len(b) - 1):
        m = (t >= b[k]) & (t < b[k + 1])
        q, _, _ = power_quantiles(delta_clean[m], nperseg=4096)
        print(f"  lap {k + 1} (spikes removed, 4096-sample segments): 90 % of delta's power below {q[1]:.3f} Hz, "
              f"99 % below {q[3]:.3f} Hz")
    ay_vr = d["vx"] * d["yawRate"]
    print(f"ayCG vs vx*yawRate: correlation {np.corrcoef(d['ayCG'], ay_vr)[0, 1]:.3f}, "
          f"slope {np.polyfit(ay_vr, d['ayCG'], 1)[0]:.3f}")


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("original", nargs="?", type=Path, default=ORIGINAL)
    ap.add_argument("--analyse-only", action="store_true", help="only print the facts, from the copy")
    a = ap.parse_args(argv)
    if not a.analyse_only:
        raw = a.original.read_bytes()
        sha = hashlib.sha256(raw).hexdigest()
        print(f"original {a.original}: {len(raw)} bytes, sha256 {sha}"
              + ("" if sha == ORIGINAL_SHA256 else "  (NOT the recorded file)"))
        text = gzip.decompress(raw).decode("ascii")
        sel = select_columns(text).encode("ascii")
        write_gzip(OUT, sel)
        n_lines = sel.count(b"\n")
        print(f"wrote {OUT}: {OUT.stat().st_size} bytes; uncompressed {len(sel)} bytes, {n_lines} lines,"
              f" sha256 (uncompressed) {hashlib.sha256(sel).hexdigest()}")
    analyse(load(OUT))
    return 0


if __name__ == "__main__":
    sys.exit(main())
