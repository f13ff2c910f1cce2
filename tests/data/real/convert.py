#!/usr/bin/env python3
"""Converts the real outlines in raw/ into trowel site files (tests/data/real/*.geojson).

Python 3 standard library only. The site files are committed; this script documents how they
were made and makes them again, byte for byte:
    python3 tests/data/real/convert.py

What it does to each outline (README.md lists the sources and what was done to each):
  * lon/lat outlines (OpenStreetMap, Fields2Cover): equirectangular projection about the mean of
    the outer ring's vertices, x = R cos(lat0) (lon - lon0), y = R (lat - lat0), angles in radians,
    R = 6 371 008.8 m (the mean Earth radius). Over a site of at most a few hundred metres the
    distortion of this projection is far below the millimetre the coordinates keep.
  * planar outlines (ETH polygon_coverage_planning) are taken as metres, as that repository uses
    them.
  * a uniform scale about the origin where the site says so (to bring a field or a 100 x 100 m
    test polygon into the 200-5 000 m2 range the corpus keeps to).
  * a shift so that the outline's bounding box starts at (0, 0), then rounding to the millimetre.
  * cleaning, and only this: a vertex equal to the one before it is dropped, and so is a vertex
    less than 0.5 mm from the straight line through its neighbours (collinear at the
    coordinates' precision). The count of dropped vertices is printed for README.md.
  * outer rings counter-clockwise, holes clockwise (RFC 7946), closed.
  * added features: an entry on some sites (2.5 m in from the middle of the longest outer edge,
    heading along that edge, or the nearest point along the edges with 2 m all round) and, on the parking deck, a synthetic column grid.
"""
import json
import math
import os
import re

HERE = os.path.dirname(os.path.abspath(__file__))
RAW = os.path.join(HERE, "raw")
EARTH_RADIUS_M = 6371008.8
COLLINEAR_TOLERANCE_M = 0.0005


# --- geometry -------------------------------------------------------------------------------

def signed_area(ring):
    return sum(ring[i - 1][0] * ring[i][1] - ring[i][0] * ring[i - 1][1]
               for i in range(len(ring))) / 2.0


def distance_to_line(p, a, b):
    dx, dy = b[0] - a[0], b[1] - a[1]
    length = math.hypot(dx, dy)
    if length == 0.0:
        return math.hypot(p[0] - a[0], p[1] - a[1])
    return abs(dx * (p[1] - a[1]) - dy * (p[0] - a[0])) / length


def distance_to_segment(p, a, b):
    dx, dy = b[0] - a[0], b[1] - a[1]
    length2 = dx * dx + dy * dy
    t = 0.0 if length2 == 0.0 else max(0.0, min(1.0, ((p[0] - a[0]) * dx + (p[1] - a[1]) * dy) / length2))
    return math.hypot(p[0] - a[0] - t * dx, p[1] - a[1] - t * dy)


def inside(p, ring):
    """Even-odd rule."""
    result = False
    n = len(ring)
    for i in range(n):
        a, b = ring[i], ring[(i + 1) % n]
        if (a[1] > p[1]) != (b[1] > p[1]):
            x = a[0] + (p[1] - a[1]) * (b[0] - a[0]) / (b[1] - a[1])
            if p[0] < x:
                result = not result
    return result


def clean(ring, stats):
    """Drops repeated vertices and vertices collinear with their neighbours (open ring in,
    open ring out), counting what it dropped."""
    if len(ring) > 1 and ring[0] == ring[-1]:
        ring = ring[:-1]  # the closing vertex, put back on output
    pts = [p for i, p in enumerate(ring) if i == 0 or p != ring[i - 1]]
    while len(pts) > 1 and pts[0] == pts[-1]:
        pts.pop()
    stats["duplicates"] += len(ring) - len(pts)
    changed = True
    while changed and len(pts) > 3:
        changed = False
        for i in range(len(pts)):
            a, p, b = pts[i - 1], pts[i], pts[(i + 1) % len(pts)]
            if distance_to_line(p, a, b) < COLLINEAR_TOLERANCE_M:
                # Only a vertex between its neighbours: one that doubles back is a spike, kept
                # for the reader to reject rather than silently cut off.
                if (p[0] - a[0]) * (b[0] - p[0]) + (p[1] - a[1]) * (b[1] - p[1]) > 0.0:
                    del pts[i]
                    stats["collinear"] += 1
                    changed = True
                    break
    return pts


def orient(ring, ccw):
    return ring if (signed_area(ring) > 0) == ccw else list(reversed(ring))


# --- inputs ---------------------------------------------------------------------------------

def parse_wkt_polygon(text):
    rings = []
    for body in re.findall(r"\(([^()]+)\)", text):
        ring = []
        for pair in body.split(","):
            lon, lat = pair.split()
            ring.append([float(lon), float(lat)])
        rings.append(ring)
    return rings


def project(rings_lonlat):
    outer = rings_lonlat[0]
    if outer[0] == outer[-1]:
        outer = outer[:-1]
    lon0 = sum(p[0] for p in outer) / len(outer)
    lat0 = sum(p[1] for p in outer) / len(outer)
    k = math.pi / 180.0 * EARTH_RADIUS_M
    c = math.cos(math.radians(lat0))
    return [[[(lon - lon0) * k * c, (lat - lat0) * k] for lon, lat in ring] for ring in rings_lonlat], (lon0, lat0)


def finish(rings, scale, stats):
    """Scales, shifts to a (0, 0) corner, rounds to mm, cleans and orients rings (outer first)."""
    rings = [[[x * scale, y * scale] for x, y in ring] for ring in rings]
    x0 = min(p[0] for p in rings[0])
    y0 = min(p[1] for p in rings[0])
    out = []
    for i, ring in enumerate(rings):
        pts = [[round(x - x0, 3) + 0.0, round(y - y0, 3) + 0.0] for x, y in ring]
        pts = clean(pts, stats)
        out.append(orient(pts, ccw=(i == 0)))
    return out


# --- added features -------------------------------------------------------------------------

def entry_for(outer, holes, inset_m=2.5):
    """A set-down pose inset_m in from an outer edge, heading along it: the middle of the longest
    edge if it is more than 2 m from every edge, hole and column, else the first such point at
    other fractions of that edge, then of the next longest edges."""
    n = len(outer)
    rings = [outer] + holes
    edges = sorted(range(n), key=lambda i: -math.dist(outer[i], outer[(i + 1) % n]))
    for e in edges:
        a, b = outer[e], outer[(e + 1) % n]
        dx, dy = b[0] - a[0], b[1] - a[1]
        length = math.hypot(dx, dy)
        # Counter-clockwise outer ring: the interior is to the left of each edge.
        nx, ny = -dy / length, dx / length
        for t in (0.5, 0.4, 0.6, 0.3, 0.7, 0.2, 0.8):
            p = [round(a[0] + t * dx + nx * inset_m, 3), round(a[1] + t * dy + ny * inset_m, 3)]
            if not inside(p, outer) or any(inside(p, h) for h in holes):
                continue
            clearance = min(distance_to_segment(p, r[i], r[(i + 1) % len(r)])
                            for r in rings for i in range(len(r)))
            if clearance > 2.0:
                return p, round(math.atan2(dy, dx), 6)
    raise SystemExit("no room for an entry")


def column_grid(outer, spacing_m, side_m, margin_m):
    """Square columns on a regular grid aligned with the outline's longest edge, kept where the
    whole column is at least margin_m inside the outline."""
    n = len(outer)
    best = max(range(n), key=lambda i: math.dist(outer[i], outer[(i + 1) % n]))
    a, b = outer[best], outer[(best + 1) % n]
    angle = math.atan2(b[1] - a[1], b[0] - a[0])
    ux, uy = math.cos(angle), math.sin(angle)
    vx, vy = -uy, ux
    cx = sum(p[0] for p in outer) / n
    cy = sum(p[1] for p in outer) / n
    reach = max(math.dist((cx, cy), p) for p in outer)
    half = side_m / 2
    columns = []
    steps = int(reach / spacing_m) + 1
    for j in range(-steps, steps + 1):
        for i in range(-steps, steps + 1):
            px = cx + (i + 0.5) * spacing_m * ux + (j + 0.5) * spacing_m * vx
            py = cy + (i + 0.5) * spacing_m * uy + (j + 0.5) * spacing_m * vy
            if not inside((px, py), outer):
                continue
            if min(distance_to_segment((px, py), outer[k], outer[(k + 1) % n]) for k in range(n)) < margin_m + half * math.sqrt(2):
                continue
            corners = []
            for su, sv in ((-1, -1), (1, -1), (1, 1), (-1, 1)):
                corners.append([round(px + half * (su * ux + sv * vx), 3) + 0.0,
                                round(py + half * (su * uy + sv * vy), 3) + 0.0])
            columns.append(((j, i), orient(corners, ccw=True)))
    columns.sort()
    return columns


# --- output ---------------------------------------------------------------------------------

def closed(ring):
    return ring + [ring[0]]


def feature(role, geometry, name, **props):
    properties = {"role": role, "name": name}
    properties.update(props)
    return {"type": "Feature", "properties": properties, "geometry": geometry}


def write_site(filename, title, rings, pour_name, entry=False, extra=(), avoid=()):
    outer, holes = rings[0], rings[1:]
    features = [feature("pour", {"type": "Polygon", "coordinates": [closed(r) for r in rings]}, pour_name)]
    features.extend(extra)
    if entry:
        p, heading = entry_for(outer, holes + list(avoid))
        features.append(feature("entry", {"type": "Point", "coordinates": p}, "set-down", heading_rad=heading))
    with open(os.path.join(HERE, filename), "w") as f:
        json.dump({"type": "FeatureCollection", "name": title, "features": features}, f, indent=1)
        f.write("\n")
    area = signed_area(outer) + sum(signed_area(h) for h in holes)
    width = max(p[0] for p in outer)
    height = max(p[1] for p in outer)
    return area, width, height


# --- the corpus -----------------------------------------------------------------------------

# OpenStreetMap footprints (raw/osm_footprints.json): file, OSM element, scale, entry, title.
OSM_SITES = [
    ("osm_alta_east_courtyard.geojson", "relation/11171165", 1.0, True,
     "Alta East Apartments, Atlanta: block with a courtyard (OSM relation 11171165)"),
    ("osm_marta_station.geojson", "way/270355840", 1.0, False,
     "Inman Park / Reynoldstown MARTA station, Atlanta: long, stepped outline (OSM way 270355840)"),
    ("osm_warehouse_atlanta.geojson", "way/270876240", 1.0, True,
     "Warehouse, Atlanta (OSM way 270876240)"),
    ("osm_industrial_atlanta.geojson", "way/270491438", 1.0, False,
     "Industrial building, Atlanta (OSM way 270491438)"),
    ("osm_commercial_narrow.geojson", "way/271015267", 1.0, True,
     "Commercial building, Atlanta: narrow and stepped (OSM way 271015267)"),
    ("osm_atlanta_motel.geojson", "way/271015393", 1.0, False,
     "Atlanta Motel: wings round a yard (OSM way 271015393)"),
    ("osm_old_tech_high.geojson", "way/271015902", 1.0, True,
     "Old Tech High, Atlanta: school with many setbacks (OSM way 271015902)"),
    ("osm_parking_deck_atlanta.geojson", "way/812914214", 1.0, False,
     "Multi-storey parking, Atlanta: one deck, outline only, short steps (OSM way 812914214)"),
    ("osm_university_hall_budapest.geojson", "way/94551367", 1.0, False,
     "University common room, Budapest: rectilinear, many short walls (OSM way 94551367)"),
    ("osm_kaiser_garage_oakland.geojson", "way/22942652", 0.6, True,
     "Kaiser Permanente parking garage, Oakland, at 0.6 scale: a notch, at an angle to the axes (OSM way 22942652)"),
    ("osm_abs_cbn_studios.geojson", "way/27261639", 1.0, False,
     "ABS-CBN Studios, Quezon City: rectilinear with a step, at an angle to the axes (OSM way 27261639)"),
]

# The parking deck with a column grid: a real deck outline, synthetic columns.
DECK = ("osm_parking_deck_columns.geojson", "way/750913942",
        "Multi-storey parking, Atlanta (OSM way 750913942) at 0.7 scale, with a synthetic 7 m column grid")
DECK_SCALE, DECK_SPACING_M, DECK_COLUMN_M, DECK_MARGIN_M = 0.7, 7.0, 0.7, 1.5

# ETH polygon_coverage_planning polygons (raw/eth_polygons.json): name, scale, entry, title.
ETH_SITES = [
    ("eth_iros", 1.0, False, "ETH polygon_coverage_planning 'iros' polygon: slanted edges, 4 holes"),
    ("eth_cleaning_polygon", 1.0, True, "ETH polygon_coverage_planning 'cleaning_polygon': 2 holes"),
    ("eth_piombino_diamond", 1.0, True, "ETH polygon_coverage_planning 'piombino_diamond': L with a diamond hole"),
    ("eth_non_convex", 1.0, False, "ETH polygon_coverage_planning 'non_convex': two long spikes"),
    ("eth_example_l", 30.0, False, "ETH polygon_coverage_planning 'example_l' at 30 x: narrow arm, small hole"),
    ("eth_epfl", 0.5, False, "ETH polygon_coverage_planning 'epfl' forest at 0.5 scale: 15 holes"),
]

# Fields2Cover sample fields (raw/*.wkt): file, raw file, scale, entry, title.
F2C_SITES = [
    ("f2c_nl_field_188.geojson", "f2c_nl_field_188.wkt", 0.4, True,
     "Fields2Cover nl_field_188 at 0.4 scale: notched field"),
    ("f2c_ee_field_130.geojson", "f2c_ee_field_130.wkt", 0.3, False,
     "Fields2Cover ee_field_130 at 0.3 scale: curved edges, 3 holes"),
]


def main():
    report = []

    def note(filename, area, width, height, stats, extra=""):
        report.append("%-40s %8.1f m2  %6.1f x %6.1f m  dropped %d duplicate, %d collinear%s" % (
            filename, area, width, height, stats["duplicates"], stats["collinear"], extra))

    with open(os.path.join(RAW, "osm_footprints.json")) as f:
        osm = {item["osm"]: item for item in json.load(f)}
    for filename, element, scale, entry, title in OSM_SITES:
        stats = {"duplicates": 0, "collinear": 0}
        rings, _ = project(osm[element]["lonlat"])
        rings = finish(rings, scale, stats)
        area, w, h = write_site(filename, title, rings, osm[element]["tags"].get("name", "slab"), entry)
        note(filename, area, w, h, stats)

    filename, element, title = DECK
    stats = {"duplicates": 0, "collinear": 0}
    rings, _ = project(osm[element]["lonlat"])
    rings = finish(rings, DECK_SCALE, stats)
    columns = column_grid(rings[0], DECK_SPACING_M, DECK_COLUMN_M, DECK_MARGIN_M)
    extra = [feature("obstacle", {"type": "Polygon", "coordinates": [closed(c)]},
                     "column %d,%d" % key) for key, c in columns]
    area, w, h = write_site(filename, title, rings, "deck", True, extra, [c for _, c in columns])
    note(filename, area, w, h, stats, ", %d columns" % len(columns))

    with open(os.path.join(RAW, "eth_polygons.json")) as f:
        eth = {item["name"]: item for item in json.load(f)}
    for name, scale, entry, title in ETH_SITES:
        stats = {"duplicates": 0, "collinear": 0}
        item = eth[name]
        rings = finish([item["hull"]] + item["holes"], scale, stats)
        area, w, h = write_site(name + ".geojson", title, rings, "slab", entry)
        note(name + ".geojson", area, w, h, stats)

    for filename, raw, scale, entry, title in F2C_SITES:
        stats = {"duplicates": 0, "collinear": 0}
        with open(os.path.join(RAW, raw)) as f:
            rings, _ = project(parse_wkt_polygon(f.read()))
        rings = finish(rings, scale, stats)
        area, w, h = write_site(filename, title, rings, "field", entry)
        note(filename, area, w, h, stats)

    print("\n".join(report))


if __name__ == "__main__":
    main()
