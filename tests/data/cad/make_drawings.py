#!/usr/bin/env python3
"""Build the CAD and GIS import fixtures, along with their truth files.

Run it from the repository root:

    python3 tests/data/cad/make_drawings.py

It writes the following into tests/data/cad/:
    slab_mm.dxf, slab_mm.truth.json      a good millimetre drawing and its truth
    open_pour.dxf, no_units.dxf, two_pours.dxf, no_pour.dxf, open_column.dxf
                                         small drawings that each break one rule
    entry_block.dxf                      an entry drawn as a rotated arrow block (cm)
    inch_full.dxf, inch_full.truth.json  inches far from the origin: POLYLINE arcs, scaled blocks
    hatch_in.dxf, entry_line_far.dxf, us_survey_ft.dxf
                                         a hatched slab with a dimension and a paper-space
                                         border; a stray heading line; US survey feet
    opening_across_edge.dxf              an opening drawn across the slab's edge
and the following into tests/data/gis/:
    warehouse_lonlat.geojson, warehouse_lonlat.truth.json
                                         a rotated slab in WGS84 lon/lat and its truth

It needs only the standard library and ezdxf (the Debian python3-ezdxf
package). Running it twice gives byte-identical files, because ezdxf is told
to write fixed timestamps and GUIDs.
"""

import json
import math
import os
import sys
from pathlib import Path

# ezdxf orders some OBJECTS entries by way of string hashing, which Python
# salts per process. Restart once with a fixed seed so the files come out the
# same on every run.
if os.environ.get("PYTHONHASHSEED") != "0":
    os.environ["PYTHONHASHSEED"] = "0"
    os.execv(sys.executable, [sys.executable] + sys.argv)

try:
    import ezdxf
except ImportError:  # e.g. a pyenv interpreter that does not see Debian's packages
    sys.path.append("/usr/lib/python3/dist-packages")
    import ezdxf

# Fixed dates and GUIDs in every header, so that reruns do not change the files.
ezdxf.options.write_fixed_meta_data_for_testing = True

HERE = Path(__file__).resolve().parent
CAD_DIR = HERE
GIS_DIR = HERE.parent / "gis"

INSUNITS_UNITLESS = 0
INSUNITS_MM = 4

# Where the drawings sit in model space, in millimetres. All local geometry
# below is given relative to this point (the lower-left of the slab's box).
ORIGIN_MM = (1250000.0, 830000.0)

# Layout of the good drawing, in local millimetres.
SLAB_W = 30000.0
SLAB_H = 20000.0
CORNER_R = 4000.0                   # upper-right corner is a quarter circle
OPENING = (13000.0, 9000.0, 2000.0, 1500.0)   # x, y of lower-left, width, height
ROUND_COLUMNS = [(5000.0, 5000.0), (5000.0, 15000.0), (24000.0, 5000.0)]
ROUND_R = 250.0
SQUARE_SIDE = 600.0
SQUARE_COLUMNS = [(8000.0, 10000.0, 30.0), (22000.0, 13000.0, 0.0)]  # x, y, deg
ENTRY = (2000.0, 2000.0)
ENTRY_HEADING = 0.0                 # radians, +x
ENTRY_TICK = 500.0
MIN_CLEAR = 3000.0


def world(x, y):
    """Local millimetres to drawing coordinates."""
    return (ORIGIN_MM[0] + x, ORIGIN_MM[1] + y)


def new_doc(units=INSUNITS_MM):
    doc = ezdxf.new("R2010", setup=False)
    doc.header["$INSUNITS"] = units
    doc.header["$MEASUREMENT"] = 1      # metric
    return doc


def add_layers(doc, names):
    for name in names:
        if name not in doc.layers:
            doc.layers.add(name)


def rect(x, y, w, h):
    """Counter-clockwise rectangle corners, in drawing coordinates."""
    return [world(x, y), world(x + w, y), world(x + w, y + h), world(x, y + h)]


def slab_outline_xyb():
    """Outline of the good slab as (x, y, bulge) in drawing coordinates.

    Counter-clockwise. The bulge on a vertex describes the arc that runs to the
    next vertex; a positive bulge turns left, which for a counter-clockwise ring
    makes the arc bow outward. A quarter circle sweeps pi/2, so the bulge is
    tan((pi/2)/4) = tan(pi/8).
    """
    b = math.tan(math.pi / 8.0)
    pts = [
        (0.0, 0.0, 0.0),
        (SLAB_W, 0.0, 0.0),
        (SLAB_W, SLAB_H - CORNER_R, b),
        (SLAB_W - CORNER_R, SLAB_H, 0.0),
        (0.0, SLAB_H, 0.0),
    ]
    return [world(x, y) + (bulge,) for x, y, bulge in pts]


def save(doc, name):
    path = CAD_DIR / name
    doc.saveas(path)
    return path


# ---------------------------------------------------------------------------
# Clearance check for the good layout (plain 2-D geometry, local mm).

def point_segment_distance(p, a, b):
    ax, ay = a
    bx, by = b
    px, py = p
    dx, dy = bx - ax, by - ay
    den = dx * dx + dy * dy
    t = 0.0 if den == 0.0 else max(0.0, min(1.0, ((px - ax) * dx + (py - ay) * dy) / den))
    return math.hypot(px - (ax + t * dx), py - (ay + t * dy))


def segments(poly):
    if len(poly) == 1:
        return [(poly[0], poly[0])]
    return [(poly[i], poly[(i + 1) % len(poly)]) for i in range(len(poly))]


def shape_distance(s1, s2):
    """Gap between two shapes, each (vertex list, radius) meaning the ring
    grown by the radius. Assumes the shapes do not overlap."""
    (p1, r1), (p2, r2) = s1, s2
    best = math.inf
    for a, b in segments(p1):
        for p in p2:
            best = min(best, point_segment_distance(p, a, b))
    for a, b in segments(p2):
        for p in p1:
            best = min(best, point_segment_distance(p, a, b))
    return best - r1 - r2


def square_corners(cx, cy, side, deg):
    h = side / 2.0
    c, s = math.cos(math.radians(deg)), math.sin(math.radians(deg))
    return [(cx + c * u - s * v, cy + s * u + c * v)
            for u, v in ((-h, -h), (h, -h), (h, h), (-h, h))]


def check_layout():
    # Dense outline: straight edges plus the arc split into fine pieces.
    cx, cy = SLAB_W - CORNER_R, SLAB_H - CORNER_R
    outline = [(0.0, 0.0), (SLAB_W, 0.0)]
    outline += [(cx + CORNER_R * math.cos(t), cy + CORNER_R * math.sin(t))
                for t in (i * (math.pi / 2) / 180 for i in range(181))]
    outline += [(0.0, SLAB_H)]
    ox, oy, ow, oh = OPENING
    opening = [(ox, oy), (ox + ow, oy), (ox + ow, oy + oh), (ox, oy + oh)]
    cols = [([c], ROUND_R) for c in ROUND_COLUMNS]
    cols += [(square_corners(x, y, SQUARE_SIDE, d), 0.0) for x, y, d in SQUARE_COLUMNS]
    edge = (outline, 0.0)
    hole = (opening, 0.0)
    if shape_distance(edge, hole) < MIN_CLEAR:
        raise SystemExit("opening too close to the slab edge")
    for i, c in enumerate(cols):
        for other, what in ((edge, "edge"), (hole, "opening")):
            if shape_distance(c, other) < MIN_CLEAR:
                raise SystemExit("column %d too close to the %s" % (i, what))
        for j in range(i + 1, len(cols)):
            if shape_distance(c, cols[j]) < MIN_CLEAR:
                raise SystemExit("columns %d and %d too close" % (i, j))


# ---------------------------------------------------------------------------
# The good drawing.

def make_slab_mm():
    check_layout()
    doc = new_doc(INSUNITS_MM)
    add_layers(doc, ["S-SLAB", "S-COLS", "A-FLOR-OPNG", "ENTRY", "A-ANNO-TEXT", "S-GRID"])

    # Block for the square column: a ring on layer 0 centred on the base point,
    # so that each insert hands its own layer to the exploded ring.
    h = SQUARE_SIDE / 2.0
    blk = doc.blocks.new(name="COL600")
    blk.add_lwpolyline([(-h, -h), (h, -h), (h, h), (-h, h)], close=True,
                       dxfattribs={"layer": "0"})

    msp = doc.modelspace()
    msp.add_lwpolyline(slab_outline_xyb(), format="xyb", close=True,
                       dxfattribs={"layer": "S-SLAB"})

    ox, oy, ow, oh = OPENING
    msp.add_lwpolyline(rect(ox, oy, ow, oh), close=True,
                       dxfattribs={"layer": "A-FLOR-OPNG"})

    for x, y in ROUND_COLUMNS:
        msp.add_circle(world(x, y), ROUND_R, dxfattribs={"layer": "S-COLS"})
    for x, y, deg in SQUARE_COLUMNS:
        msp.add_blockref("COL600", world(x, y),
                         dxfattribs={"layer": "S-COLS", "rotation": deg})

    ex, ey = ENTRY
    msp.add_point(world(ex, ey), dxfattribs={"layer": "ENTRY"})
    msp.add_line(world(ex, ey),
                 world(ex + ENTRY_TICK * math.cos(ENTRY_HEADING),
                       ey + ENTRY_TICK * math.sin(ENTRY_HEADING)),
                 dxfattribs={"layer": "ENTRY"})

    msp.add_text("SLAB S1 - POUR 1",
                 dxfattribs={"layer": "A-ANNO-TEXT", "height": 500.0,
                             "insert": world(3000.0, 18000.0)})
    mtext = msp.add_mtext("GROUND FLOOR\\PC30/37, POWER FLOAT FINISH",
                          dxfattribs={"layer": "A-ANNO-TEXT", "char_height": 350.0})
    mtext.dxf.insert = world(16000.0, 3000.0)

    # Structural grid: lines running past the slab on every side, and one
    # bubble below the slab on the same (unmapped) layer.
    over = 1000.0
    for gx in (5000.0, 15000.0, 25000.0):
        msp.add_line(world(gx, -over), world(gx, SLAB_H + over),
                     dxfattribs={"layer": "S-GRID"})
    for gy in (5000.0, 15000.0):
        msp.add_line(world(-over, gy), world(SLAB_W + over, gy),
                     dxfattribs={"layer": "S-GRID"})
    msp.add_circle(world(5000.0, -over - 500.0), 500.0, dxfattribs={"layer": "S-GRID"})
    msp.add_text("1", dxfattribs={"layer": "S-GRID", "height": 400.0,
                                  "insert": world(4880.0, -over - 700.0)})

    save(doc, "slab_mm.dxf")

    # Truth, in metres, relative to ORIGIN_MM.
    mm = 1e-3
    rect_area = SLAB_W * SLAB_H
    corner_square = CORNER_R * CORNER_R
    quarter_disc = math.pi * CORNER_R * CORNER_R / 4.0
    pour_area_m2 = (rect_area - corner_square + quarter_disc) * mm * mm
    opening_area_m2 = ow * oh * mm * mm
    truth = {
        "description": "slab_mm.dxf in metres; frame origin is the lower-left "
                       "corner of the slab's bounding box, given in origin_mm",
        "origin_mm": [ORIGIN_MM[0], ORIGIN_MM[1]],
        "insunits": INSUNITS_MM,
        "outline_bbox_m": [0.0, 0.0, SLAB_W * mm, SLAB_H * mm],
        "corner_arc": {"centre_m": [(SLAB_W - CORNER_R) * mm, (SLAB_H - CORNER_R) * mm],
                       "radius_m": CORNER_R * mm, "bulge": math.tan(math.pi / 8.0)},
        "pour_area_m2": pour_area_m2,
        "opening_area_m2": opening_area_m2,
        "pour_less_opening_m2": pour_area_m2 - opening_area_m2,
        "opening_m": {"x_min": ox * mm, "y_min": oy * mm,
                      "x_max": (ox + ow) * mm, "y_max": (oy + oh) * mm},
        "round_columns": [{"x_m": x * mm, "y_m": y * mm, "radius_m": ROUND_R * mm}
                          for x, y in ROUND_COLUMNS],
        "square_columns": [{"x_m": x * mm, "y_m": y * mm, "side_m": SQUARE_SIDE * mm,
                            "rotation_deg": deg,
                            "area_m2": SQUARE_SIDE * SQUARE_SIDE * mm * mm}
                           for x, y, deg in SQUARE_COLUMNS],
        "column_count": len(ROUND_COLUMNS) + len(SQUARE_COLUMNS),
        "entry": {"x_m": ex * mm, "y_m": ey * mm, "heading_rad": ENTRY_HEADING},
        "ignored_layers": ["A-ANNO-TEXT", "S-GRID"],
    }
    write_json(CAD_DIR / "slab_mm.truth.json", truth)


# ---------------------------------------------------------------------------
# Drawings that each break one rule.

def make_bad_drawings():
    # Outline left open: four corners, no closing flag, last point != first.
    doc = new_doc()
    add_layers(doc, ["S-SLAB"])
    doc.modelspace().add_lwpolyline(rect(0.0, 0.0, SLAB_W, SLAB_H), close=False,
                                    dxfattribs={"layer": "S-SLAB"})
    save(doc, "open_pour.dxf")

    # A sound 10 x 8 m slab, but the drawing does not say what its units are.
    doc = new_doc(INSUNITS_UNITLESS)
    add_layers(doc, ["S-SLAB"])
    doc.modelspace().add_lwpolyline(rect(0.0, 0.0, 10000.0, 8000.0), close=True,
                                    dxfattribs={"layer": "S-SLAB"})
    save(doc, "no_units.dxf")

    # Two separate outlines on the slab layer.
    doc = new_doc()
    add_layers(doc, ["S-SLAB"])
    msp = doc.modelspace()
    msp.add_lwpolyline(rect(0.0, 0.0, 10000.0, 8000.0), close=True,
                       dxfattribs={"layer": "S-SLAB"})
    msp.add_lwpolyline(rect(15000.0, 0.0, 12000.0, 6000.0), close=True,
                       dxfattribs={"layer": "S-SLAB"})
    save(doc, "two_pours.dxf")

    # Nothing on the slab layer: a wall ring and a label only.
    doc = new_doc()
    add_layers(doc, ["A-WALL", "A-ANNO-TEXT"])
    msp = doc.modelspace()
    msp.add_lwpolyline(rect(0.0, 0.0, 10000.0, 8000.0), close=True,
                       dxfattribs={"layer": "A-WALL"})
    msp.add_text("WALL LAYOUT ONLY",
                 dxfattribs={"layer": "A-ANNO-TEXT", "height": 300.0,
                             "insert": world(1000.0, 4000.0)})
    save(doc, "no_pour.dxf")

    # A sound 10 x 8 m slab with a column drawn as three sides of a square.
    doc = new_doc()
    add_layers(doc, ["S-SLAB", "S-COLS"])
    msp = doc.modelspace()
    msp.add_lwpolyline(rect(0.0, 0.0, 10000.0, 8000.0), close=True,
                       dxfattribs={"layer": "S-SLAB"})
    msp.add_lwpolyline([world(4700.0, 3700.0), world(5300.0, 3700.0),
                        world(5300.0, 4300.0), world(4700.0, 4300.0)], close=False,
                       dxfattribs={"layer": "S-COLS"})
    save(doc, "open_column.dxf")


def make_entry_block():
    # A 12 x 9 m slab in centimetres whose entry is an arrow block inserted on the ENTRY layer,
    # turned 90 degrees: the heading is the insert's rotation (+y), the point its insert point.
    doc = new_doc(5)  # $INSUNITS 5: centimetres
    add_layers(doc, ["SLAB", "ENTRY"])
    arrow = doc.blocks.new(name="ARROW")
    arrow.add_line((0.0, 0.0), (60.0, 0.0), dxfattribs={"layer": "0"})
    arrow.add_line((60.0, 0.0), (45.0, 10.0), dxfattribs={"layer": "0"})
    arrow.add_line((60.0, 0.0), (45.0, -10.0), dxfattribs={"layer": "0"})
    msp = doc.modelspace()
    msp.add_lwpolyline([(0.0, 0.0), (1200.0, 0.0), (1200.0, 900.0), (0.0, 900.0)], close=True,
                       dxfattribs={"layer": "SLAB"})
    msp.add_blockref("ARROW", (250.0, 200.0), dxfattribs={"layer": "ENTRY", "rotation": 90.0})
    save(doc, "entry_block.dxf")


def make_inch_drawing():
    # A 900 x 600 in slab at (5e6, 2e6) in: an old-style POLYLINE with a convex quarter arc
    # (r 120) at the lower right and a concave half-circle notch (r 60) in the top edge, three
    # round columns as one block inserted at three scales, an opening, an entry and an exit as
    # short lines. Its plan once lost the second pass: the first ended turning in place on the
    # edge of where the machine's centre may go, micrometres outside it.
    doc = new_doc(1)  # inches
    add_layers(doc, ["s-slab", "s-cols", "a-flor-opng", "entry", "exit"])
    msp = doc.modelspace()
    x0, y0 = 5000000.0, 2000000.0
    b = math.tan(math.pi / 8)
    corners = [(0, 0, 0), (780, 0, b), (900, 120, 0), (900, 600, 0), (500, 600, -1.0),
               (380, 600, 0), (0, 600, 0)]
    outline = msp.add_polyline2d([(x0 + x, y0 + y) for x, y, _ in corners], close=True,
                                 dxfattribs={"layer": "s-slab"})
    for vertex, (_, _, bulge) in zip(outline.vertices, corners):
        vertex.dxf.bulge = bulge
    column = doc.blocks.new("C12")
    column.add_circle((0, 0), 6, dxfattribs={"layer": "0"})
    for x, y, scale in [(200, 200, 1), (600, 200, 2), (200, 450, 1.5)]:
        msp.add_blockref("C12", (x0 + x, y0 + y),
                         dxfattribs={"layer": "s-cols", "xscale": scale, "yscale": scale})
    msp.add_lwpolyline([(x0 + 400, y0 + 300), (x0 + 460, y0 + 300), (x0 + 460, y0 + 360),
                        (x0 + 400, y0 + 360)], close=True, dxfattribs={"layer": "a-flor-opng"})
    msp.add_line((x0 + 60, y0 + 60), (x0 + 60, y0 + 90), dxfattribs={"layer": "entry"})
    msp.add_line((x0 + 840, y0 + 540), (x0 + 870, y0 + 540), dxfattribs={"layer": "exit"})
    save(doc, "inch_full.dxf")
    inch = 0.0254
    net = (900 * 600 - (120 ** 2 - math.pi * 120 ** 2 / 4) - math.pi * 60 ** 2 / 2
           - 60 * 60) * inch * inch
    write_json(CAD_DIR / "inch_full.truth.json", {
        "pour_less_opening_m2": net,
        "round_columns": [{"x_m": x * inch, "y_m": y * inch, "radius_m": 6 * scale * inch}
                          for x, y, scale in [(200, 200, 1), (600, 200, 2), (200, 450, 1.5)]],
        "entry": {"x_m": 60 * inch, "y_m": 60 * inch, "heading_rad": math.pi / 2},
        "exit": {"x_m": 840 * inch, "y_m": 540 * inch, "heading_rad": 0.0},
    })


def make_annotated():
    # What real drawings carry besides the slab, each on a layer that has a role:
    #   hatch_in.dxf: a 40 x 25 ft slab in inches drawn as a SOLID HATCH (with a 3 x 2 ft hole),
    #     a dimension on the slab layer, a sheet border in paper space on the slab layer, and an
    #     entry point with a heading line.
    #   entry_line_far.dxf: an entry point and a heading line drawn somewhere else.
    #   us_survey_ft.dxf: a 50 x 30 US-survey-foot slab ($INSUNITS 21).
    doc = new_doc(1)  # inches
    add_layers(doc, ["SLAB", "ENTRY"])
    msp = doc.modelspace()
    outer = [(0.0, 0.0), (480.0, 0.0), (480.0, 300.0), (0.0, 300.0)]
    hole = [(200.0, 120.0), (236.0, 120.0), (236.0, 144.0), (200.0, 144.0)]
    hatch = msp.add_hatch(dxfattribs={"layer": "SLAB"})
    hatch.paths.add_polyline_path(outer, is_closed=True, flags=1)  # external
    hatch.paths.add_polyline_path(hole, is_closed=True, flags=0)
    dim = msp.add_linear_dim(base=(0.0, -24.0), p1=(0.0, 0.0), p2=(480.0, 0.0),
                             dxfattribs={"layer": "SLAB"})
    dim.render()
    msp.add_point((24.0, 24.0), dxfattribs={"layer": "ENTRY"})
    msp.add_line((24.0, 24.0), (24.0, 36.0), dxfattribs={"layer": "ENTRY"})
    layout = doc.layouts.get("Layout1")
    layout.add_lwpolyline([(0.0, 0.0), (420.0, 0.0), (420.0, 297.0), (0.0, 297.0)], close=True,
                          dxfattribs={"layer": "SLAB"})
    save(doc, "hatch_in.dxf")

    doc = new_doc(6)  # metres
    add_layers(doc, ["SLAB", "ENTRY"])
    msp = doc.modelspace()
    msp.add_lwpolyline([(0.0, 0.0), (12.0, 0.0), (12.0, 9.0), (0.0, 9.0)], close=True,
                       dxfattribs={"layer": "SLAB"})
    msp.add_point((2.0, 2.0), dxfattribs={"layer": "ENTRY"})
    msp.add_line((10.0, 7.0), (10.0, 8.0), dxfattribs={"layer": "ENTRY"})
    save(doc, "entry_line_far.dxf")

    doc = new_doc(21)  # US survey feet
    add_layers(doc, ["SLAB"])
    doc.modelspace().add_lwpolyline([(0.0, 0.0), (50.0, 0.0), (50.0, 30.0), (0.0, 30.0)],
                                    close=True, dxfattribs={"layer": "SLAB"})
    save(doc, "us_survey_ft.dxf")

    # An opening drawn across the slab's edge: refused, naming the opening's entity.
    doc = new_doc(6)
    add_layers(doc, ["SLAB", "OPENING"])
    msp = doc.modelspace()
    msp.add_lwpolyline([(0.0, 0.0), (12.0, 0.0), (12.0, 9.0), (0.0, 9.0)], close=True,
                       dxfattribs={"layer": "SLAB"})
    msp.add_lwpolyline([(5.0, 8.0), (7.0, 8.0), (7.0, 9.5), (5.0, 9.5)], close=True,
                       dxfattribs={"layer": "OPENING"})
    save(doc, "opening_across_edge.dxf")


# ---------------------------------------------------------------------------
# The lon/lat warehouse.

WGS84_A = 6378137.0
WGS84_F = 1.0 / 298.257223563
LON0 = 8.5400
LAT0 = 47.3700
WH_LEN = 60.0
WH_WID = 40.0
WH_ROT_DEG = 25.0


def local_to_lonlat(x, y):
    """East/north metres about (LON0, LAT0) to degrees, with the meridional
    and prime-vertical radii taken at the centre latitude and the
    second-order terms for meridian convergence included."""
    e2 = WGS84_F * (2.0 - WGS84_F)
    phi0 = math.radians(LAT0)
    s = math.sin(phi0)
    w = 1.0 - e2 * s * s
    m = WGS84_A * (1.0 - e2) / w ** 1.5
    n = WGS84_A / math.sqrt(w)
    t = math.tan(phi0)
    c = math.cos(phi0)
    dlat = y / m - x * x * t / (2.0 * m * n)
    dlon = x / (n * c) + x * y * t / (m * n * c)
    return LON0 + math.degrees(dlon), LAT0 + math.degrees(dlat)


def slab_to_local(u, v):
    """Slab axes (u along the 60 m side, v along the 40 m side) to east/north."""
    a = math.radians(WH_ROT_DEG)
    return (u * math.cos(a) - v * math.sin(a), u * math.sin(a) + v * math.cos(a))


def fmt10(v):
    return "%.10f" % v


def emit(value, indent=0):
    """Small JSON writer: like json.dumps with indent 1, except that a
    [lon, lat] pair is written on one line with ten decimals."""
    pad = " " * indent
    inner = " " * (indent + 1)
    if isinstance(value, LonLat):
        return "[%s, %s]" % (fmt10(value.lon), fmt10(value.lat))
    if isinstance(value, dict):
        if not value:
            return "{}"
        items = ["%s%s: %s" % (inner, json.dumps(k), emit(v, indent + 1))
                 for k, v in value.items()]
        return "{\n" + ",\n".join(items) + "\n" + pad + "}"
    if isinstance(value, list):
        if not value:
            return "[]"
        items = [inner + emit(v, indent + 1) for v in value]
        return "[\n" + ",\n".join(items) + "\n" + pad + "]"
    return json.dumps(value)


class LonLat:
    def __init__(self, lon, lat):
        self.lon, self.lat = lon, lat


def write_json(path, obj):
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(emit(obj) + "\n", encoding="utf-8")


def make_warehouse():
    hu, hv = WH_LEN / 2.0, WH_WID / 2.0
    # Counter-clockwise in the slab frame, so also after rotation.
    corners = [slab_to_local(u, v) for u, v in ((-hu, -hv), (hu, -hv), (hu, hv), (-hu, hv))]
    ring = [LonLat(*local_to_lonlat(x, y)) for x, y in corners]
    ring.append(ring[0])

    columns = []
    k = 1
    for v in (-8.0, 8.0):
        for u in (-15.0, 0.0, 15.0):
            x, y = slab_to_local(u, v)
            columns.append(("C%d" % k, x, y))
            k += 1
    heading = math.radians(WH_ROT_DEG)
    entry = slab_to_local(-hu + 3.0, -hv + 3.0)

    features = [{
        "type": "Feature",
        "properties": {"role": "pour", "name": "slab"},
        "geometry": {"type": "Polygon", "coordinates": [ring]},
    }]
    for name, x, y in columns:
        features.append({
            "type": "Feature",
            "properties": {"role": "obstacle", "name": name, "radius_m": 0.3},
            "geometry": {"type": "Point", "coordinates": LonLat(*local_to_lonlat(x, y))},
        })
    features.append({
        "type": "Feature",
        "properties": {"role": "entry", "name": "set-down", "heading_rad": heading},
        "geometry": {"type": "Point", "coordinates": LonLat(*local_to_lonlat(*entry))},
    })
    write_json(GIS_DIR / "warehouse_lonlat.geojson",
               {"type": "FeatureCollection", "name": "warehouse lonlat",
                "features": features})

    truth = {
        "description": "warehouse_lonlat.geojson in local east/north metres about "
                       "centre_lonlat; 60 x 40 m slab turned 25 degrees "
                       "counter-clockwise; lon/lat written from these with "
                       "WGS84 M and N at the centre latitude plus second-order terms",
        "pour_area_m2": WH_LEN * WH_WID,
        "rotation_deg": WH_ROT_DEG,
        "corners_m": [[x, y] for x, y in corners],
        "columns_m": [{"name": name, "x_m": x, "y_m": y, "radius_m": 0.3}
                      for name, x, y in columns],
        "entry_m": {"x_m": entry[0], "y_m": entry[1], "heading_rad": heading},
        "centre_lonlat": [LON0, LAT0],
    }
    write_json(GIS_DIR / "warehouse_lonlat.truth.json", truth)


def main():
    CAD_DIR.mkdir(parents=True, exist_ok=True)
    GIS_DIR.mkdir(parents=True, exist_ok=True)
    make_slab_mm()
    make_bad_drawings()
    make_entry_block()
    make_annotated()
    make_inch_drawing()
    make_warehouse()


if __name__ == "__main__":
    main()
