"""The joint-velocity spectrum of generated and real motion as an SVG plot, from the BVH files
`mtk eval vrnn --save DIR` kept (read with tests/tools/motion_figures.py):

    mtk eval vrnn $DATA --save /tmp/eval
    /usr/bin/python3 scripts/vrnn_spectrum.py /tmp/eval docs/images/vrnn_spectrum.svg

Per 128-frame window, the power spectrum (DFT, Hann window) of every coordinate of every
joint's velocity (world positions, 30 fps), averaged over joints and windows; each curve is
scaled to the same total power, so the plot compares shapes: where generated motion puts
more of its movement than real motion does. Jitter shows as a raised right-hand side."""
import pathlib
import sys

import numpy as np

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[1] / "tests" / "tools"))
import motion_figures as figures  # noqa: E402


def spectrum(windows):
    velocity = np.stack([np.diff(w, axis=0) * figures.FPS for w, _ in windows])  # (n, 127, 19, 3)
    velocity = velocity - velocity.mean(axis=1, keepdims=True)
    taper = np.hanning(velocity.shape[1])[None, :, None, None]
    power = np.abs(np.fft.rfft(velocity * taper, axis=1)) ** 2
    power = power.mean(axis=(0, 2, 3))
    hz = np.fft.rfftfreq(velocity.shape[1], 1 / figures.FPS)
    return hz[1:], power[1:] / power[1:].sum()


def main(folder, out):
    folder = pathlib.Path(folder)
    def windows(name, last):
        return [w for f in sorted((folder / name).glob("*.bvh")) for w in figures.windows_of(figures.rig_positions(f), last)]
    curves = [("generated (mtk synth vrnn)", "#c0392b", windows("generated", True)),
              ("real, training clips", "#1f4e9c", windows("train", False)),
              ("real, held-out clips", "#6c9bd2", windows("real", False))]
    width, height, left, right, top, bottom = 720, 420, 70, 20, 30, 50
    lo, hi = -4.5, -0.5  # log10 of the share of power per bin
    def x(hz):
        return left + (width - left - right) * hz / 15.0
    def y(v):
        return top + (height - top - bottom) * (hi - np.clip(v, lo, hi)) / (hi - lo)
    parts = [f'<svg xmlns="http://www.w3.org/2000/svg" width="{width}" height="{height}" font-family="sans-serif" font-size="12">',
             f'<rect width="{width}" height="{height}" fill="white"/>']
    for hz in range(0, 16, 1):
        parts.append(f'<line x1="{x(hz):.1f}" y1="{top}" x2="{x(hz):.1f}" y2="{height - bottom}" stroke="#eee"/>')
        if hz % 5 == 0:
            parts.append(f'<text x="{x(hz):.1f}" y="{height - bottom + 16}" text-anchor="middle">{hz}</text>')
    for e in range(-4, 0):
        parts.append(f'<line x1="{left}" y1="{y(e):.1f}" x2="{width - right}" y2="{y(e):.1f}" stroke="#eee"/>')
        parts.append(f'<text x="{left - 6}" y="{y(e) + 4:.1f}" text-anchor="end">1e{e}</text>')
    parts.append(f'<text x="{(left + width - right) / 2}" y="{height - 12}" text-anchor="middle">frequency (Hz)</text>')
    parts.append(f'<text x="16" y="{(top + height - bottom) / 2}" text-anchor="middle" '
                 f'transform="rotate(-90 16 {(top + height - bottom) / 2})">share of joint-velocity power</text>')
    for k, (label, colour, ws) in enumerate(curves):
        hz, power = spectrum(ws)
        points = " ".join(f"{x(h):.1f},{y(np.log10(p)):.1f}" for h, p in zip(hz, power) if h <= 15)
        parts.append(f'<polyline points="{points}" fill="none" stroke="{colour}" stroke-width="2"/>')
        parts.append(f'<line x1="{width - 330}" y1="{top + 12 + 18 * k}" x2="{width - 305}" y2="{top + 12 + 18 * k}" '
                     f'stroke="{colour}" stroke-width="2"/>')
        parts.append(f'<text x="{width - 298}" y="{top + 16 + 18 * k}">{label}, {len(ws)} windows</text>')
    parts.append("</svg>")
    pathlib.Path(out).write_text("\n".join(parts) + "\n")


if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2])
