#!/usr/bin/env python3
"""Writes the seeded random sites of tests/data/random/ (trowel site files, metres, x east, y north).

Python 3 standard library only; each site has its own seed, so the same script writes the same
files (random.Random's Mersenne Twister and its uniform/randint/choice are stable across Python 3
versions). The files are committed so the tests do not need Python:
    python3 tests/data/random/make_random_sites.py

A site is a W x H rectangle with some corners cut off at a slant, then, along each side, a few
outward features: narrow bays (rectangular or tapering arms 2-4.5 m wide, the machine being 1.8 m
across its discs), nubs (small steps, 0.6-1.8 m) and wide bays. Every feature stays inside its
side's outward normal strip, and the chamfered rectangle is convex, so features of different
sides never meet: the outline is simple by construction. Some sites get a blockout hole, some a
grid of columns (square or round, some with clearance_m) kept well inside the slab, some an entry.
"""
import json
import math
import os
import random

HERE = os.path.dirname(os.path.abspath(__file__))


def distance_to_segment(p, a, b):
    dx, dy = b[0] - a[0], b[1] - a[1]
    length2 = dx * dx + dy * dy
    t = 0.0 if length2 == 0.0 else max(0.0, min(1.0, ((p[0] - a[0]) * dx + (p[1] - a[1]) * dy) / length2))
    return math.hypot(p[0] - a[0] - t * dx, p[1] - a[1] - t * dy)


def inside(p, ring):
    result = False
    for i in range(len(ring)):
        a, b = ring[i], ring[(i + 1) % len(ring)]
        if (a[1] > p[1]) != (b[1] > p[1]):
            if p[0] < a[0] + (p[1] - a[1]) * (b[0] - a[0]) / (b[1] - a[1]):
                result = not result
    return result


def clearance(p, rings):
    return min(distance_to_segment(p, r[i], r[(i + 1) % len(r)]) for r in rings for i in range(len(r)))


def rounded(ring):
    return [[round(x, 3) + 0.0, round(y, 3) + 0.0] for x, y in ring]


def closed(ring):
    return ring + [ring[0]]


def make_outline(rng, width, height, chamfer_p, features_per_side, kinds):
    """The outer ring (counter-clockwise) and a log of what was put where."""
    corners = [(0.0, 0.0), (width, 0.0), (width, height), (0.0, height)]
    short = min(width, height)
    # Each corner either stays or is cut at a slant: (along the side into it, along the side out).
    cuts = []
    for _ in corners:
        if rng.random() < chamfer_p:
            cuts.append((rng.uniform(0.08, 0.3) * short, rng.uniform(0.08, 0.3) * short))
        else:
            cuts.append((0.0, 0.0))
    ring, log = [], []
    for i in range(4):
        a, b = corners[i], corners[(i + 1) % 4]
        length = math.dist(a, b)
        ux, uy = (b[0] - a[0]) / length, (b[1] - a[1]) / length
        nx, ny = uy, -ux  # outward normal of a counter-clockwise side
        start = cuts[i][1]  # the cut at this side's first corner, along this side
        end = length - cuts[(i + 1) % 4][0]
        ring.append((a[0] + ux * start, a[1] + uy * start))
        # Features in disjoint slots along the straight part, clear of its ends by 1.5 m.
        slots = []
        for _ in range(features_per_side):
            kind = rng.choice(kinds)
            if kind == "bay":
                w, d, taper = rng.uniform(2.0, 4.5), rng.uniform(5.0, 14.0), 0.0
            elif kind == "taper":
                w, d = rng.uniform(3.5, 6.0), rng.uniform(5.0, 12.0)
                taper = rng.uniform(0.2, 0.4) * w
            elif kind == "nub":
                w, d, taper = rng.uniform(0.6, 1.8), rng.uniform(0.4, 1.5), 0.0
            else:  # a wide bay
                w, d, taper = rng.uniform(6.0, 12.0), rng.uniform(3.0, 8.0), 0.0
            s = rng.uniform(start + 1.5, end - 1.5 - w) if end - start - 3.0 > w else None
            if s is None or any(s < o + ow + 1.5 and o < s + w + 1.5 for o, ow, _, _, _ in slots):
                continue
            slots.append((s, w, d, taper, kind))
        for s, w, d, taper, kind in sorted(slots):
            p0 = (a[0] + ux * s, a[1] + uy * s)
            p1 = (a[0] + ux * (s + w), a[1] + uy * (s + w))
            ring.append(p0)
            ring.append((p0[0] + ux * taper + nx * d, p0[1] + uy * taper + ny * d))
            ring.append((p1[0] - ux * taper + nx * d, p1[1] - uy * taper + ny * d))
            ring.append(p1)
            log.append("%s %.1f x %.1f m on side %d" % (kind, w, d, i))
        ring.append((a[0] + ux * end, a[1] + uy * end))
    # Drop the repeated points left where a corner was not cut.
    out = []
    for p in ring:
        q = (round(p[0], 3), round(p[1], 3))
        if not out or q != out[-1]:
            out.append(q)
    if out[0] == out[-1]:
        out.pop()
    return out, log


def feature(role, geometry, name, **props):
    properties = {"role": role, "name": name}
    properties.update(props)
    return {"type": "Feature", "properties": properties, "geometry": geometry}


def make_site(spec):
    rng = random.Random(spec["seed"])
    width = rng.uniform(*spec["width"])
    height = rng.uniform(*spec["height"])
    outer, log = make_outline(rng, width, height, spec.get("chamfer", 0.5), spec.get("features", 2),
                              spec.get("kinds", ["bay", "taper", "nub", "wide"]))
    outer = rounded(outer)
    holes = []
    if spec.get("hole"):
        hw, hh = rng.uniform(2.0, 6.0), rng.uniform(2.0, 6.0)
        hx, hy = rng.uniform(4.0, width - 4.0 - hw), rng.uniform(4.0, height - 4.0 - hh)
        holes.append(rounded([(hx, hy), (hx, hy + hh), (hx + hw, hy + hh), (hx + hw, hy)]))  # clockwise
        log.append("blockout %.1f x %.1f m" % (hw, hh))
    features = [feature("pour", {"type": "Polygon", "coordinates": [closed(r) for r in [outer] + holes]}, "slab")]
    obstacles = []
    grid = spec.get("columns")
    if grid:
        spacing = rng.uniform(*grid)
        ox, oy = rng.uniform(0.0, spacing), rng.uniform(0.0, spacing)
        round_columns = rng.random() < 0.5
        buffer_m = rng.choice([0.0, 0.1, 0.3])
        count = 0
        for j in range(int(height / spacing) + 2):
            for i in range(int(width / spacing) + 2):
                c = (ox + i * spacing, oy + j * spacing)
                if not inside(c, outer) or any(inside(c, h) for h in holes):
                    continue
                if clearance(c, [outer] + holes) < 2.0:
                    continue
                count += 1
                props = {"clearance_m": buffer_m} if buffer_m else {}
                name = "column %d,%d" % (j, i)
                if round_columns:
                    r = round(rng.uniform(0.15, 0.35), 3)
                    features.append(feature("obstacle", {"type": "Point", "coordinates": [round(c[0], 3), round(c[1], 3)]},
                                            name, radius_m=r, **props))
                    obstacles.append(rounded([(c[0] - r, c[1] - r), (c[0] + r, c[1] - r), (c[0] + r, c[1] + r), (c[0] - r, c[1] + r)]))
                else:
                    h = rng.uniform(0.2, 0.4)
                    sq = rounded([(c[0] - h, c[1] - h), (c[0] + h, c[1] - h), (c[0] + h, c[1] + h), (c[0] - h, c[1] + h)])
                    features.append(feature("obstacle", {"type": "Polygon", "coordinates": [closed(sq)]}, name, **props))
                    obstacles.append(sq)
        log.append("%d %s columns on a %.1f m grid%s" % (count, "round" if round_columns else "square", spacing,
                                                          ", clearance_m %.1f" % buffer_m if buffer_m else ""))
    if spec.get("entry"):
        # Candidates 2.5 m in from the rectangle's sides; the first with 2.2 m all round.
        candidates = [(width / 2, 2.5, 0.0), (width - 2.5, height / 2, math.pi / 2),
                      (width / 2, height - 2.5, math.pi), (2.5, height / 2, -math.pi / 2),
                      (width / 3, height / 3, 0.0)]
        for x, y, heading in candidates:
            p = (round(x, 3), round(y, 3))
            if inside(p, outer) and not any(inside(p, h) for h in holes) and clearance(p, [outer] + holes + obstacles) > 2.2:
                features.append(feature("entry", {"type": "Point", "coordinates": list(p)}, "set-down",
                                        heading_rad=round(heading, 6)))
                log.append("entry at (%.1f, %.1f)" % p)
                break
        else:
            raise SystemExit("%s: no room for an entry" % spec["file"])
    title = "Random site, seed %d: %.0f x %.0f m; %s" % (spec["seed"], width, height, "; ".join(log) or "plain")
    with open(os.path.join(HERE, spec["file"]), "w") as f:
        json.dump({"type": "FeatureCollection", "name": title, "features": features}, f, indent=1)
        f.write("\n")
    print("%-28s %s" % (spec["file"], title))


SITES = [
    {"file": "random_01_bays.geojson", "seed": 101, "width": (30, 45), "height": (20, 30), "kinds": ["bay", "taper"], "entry": True},
    {"file": "random_02_nubs.geojson", "seed": 202, "width": (25, 40), "height": (18, 28), "kinds": ["nub"], "features": 3},
    {"file": "random_03_slanted.geojson", "seed": 303, "width": (25, 45), "height": (25, 40), "chamfer": 1.0, "features": 1, "entry": True},
    {"file": "random_04_columns.geojson", "seed": 404, "width": (35, 50), "height": (25, 35), "features": 1, "columns": (6.0, 9.0), "entry": True},
    {"file": "random_05_mixed.geojson", "seed": 505, "width": (30, 50), "height": (20, 35), "features": 3},
    {"file": "random_06_hole_columns.geojson", "seed": 606, "width": (30, 45), "height": (25, 40), "hole": True, "columns": (7.0, 9.0)},
    {"file": "random_07_narrow.geojson", "seed": 707, "width": (14, 20), "height": (35, 50), "kinds": ["bay", "nub"], "features": 2, "entry": True},
    {"file": "random_08_small.geojson", "seed": 808, "width": (14, 22), "height": (12, 18), "features": 1},
    {"file": "random_09_tapers.geojson", "seed": 909, "width": (30, 45), "height": (20, 30), "kinds": ["taper", "wide"], "chamfer": 0.7, "hole": True},
    {"file": "random_10_grid_bays.geojson", "seed": 1010, "width": (40, 55), "height": (25, 35), "kinds": ["bay", "nub"], "columns": (6.0, 8.0), "entry": True},
]


def main():
    for spec in SITES:
        make_site(spec)


if __name__ == "__main__":
    main()
