#!/usr/bin/env python3
"""Writes the example sites in maps/ (GeoJSON, site frame in metres: x east, y north).

The files are committed; this script only documents how they were made and regenerates them:
    python3 maps/make_maps.py
"""
import json
import math
import os

HERE = os.path.dirname(os.path.abspath(__file__))


def ring(points):
    pts = [[round(x, 4) + 0.0, round(y, 4) + 0.0] for x, y in points]  # + 0.0: no "-0.0"
    return pts + [pts[0]]


def rect(x0, y0, x1, y1):
    return [(x0, y0), (x1, y0), (x1, y1), (x0, y1)]


def square(cx, cy, side):
    h = side / 2
    return rect(cx - h, cy - h, cx + h, cy + h)


def feature(role, geometry, name=None, **props):
    properties = {"role": role}
    if name:
        properties["name"] = name
    properties.update(props)
    return {"type": "Feature", "properties": properties, "geometry": geometry}


def polygon(outer, holes=()):
    return {"type": "Polygon", "coordinates": [ring(outer)] + [ring(h) for h in holes]}


def point(x, y):
    return {"type": "Point", "coordinates": [x, y]}


def write(filename, name, features):
    with open(os.path.join(HERE, filename), "w") as f:
        json.dump({"type": "FeatureCollection", "name": name, "features": features}, f, indent=1)
        f.write("\n")


def main():
    write("rectangle.geojson", "Plain rectangle 30 x 20 m", [
        feature("pour", polygon(rect(0, 0, 30, 20)), "slab"),
        feature("entry", point(1.5, 1.5), "set-down", heading_rad=0.0),
        feature("exit", point(28.5, 18.5), "lift-off"),
    ])

    # A 72 x 48 m warehouse bay: 5 x 3 grid of columns on 12 m centres, square and round,
    # 0.4-0.6 m, each with a 0.3 m clearance for the column's isolation joint.
    columns = []
    sizes = [0.4, 0.5, 0.6]
    for j, y in enumerate((12.0, 24.0, 36.0)):
        for i, x in enumerate((12.0, 24.0, 36.0, 48.0, 60.0)):
            label = "column %s%d" % ("ABC"[j], i + 1)
            size = sizes[(i + j) % 3]
            if (i + j) % 2 == 0:
                columns.append(feature("obstacle", polygon(square(x, y, size)), label, clearance_m=0.3))
            else:
                columns.append(feature("obstacle", point(x, y), label, radius_m=size / 2, clearance_m=0.3))
    write("warehouse_bay.geojson", "Warehouse bay 72 x 48 m, 15 columns", [
        feature("pour", polygon(rect(0, 0, 72, 48)), "bay 3"),
        *columns,
        feature("entry", point(2.0, 2.0), "dock door", heading_rad=0.0),
        feature("exit", point(70.0, 46.0), "far corner", heading_rad=math.pi),
    ])

    write("l_shape.geojson", "L-shaped slab", [
        feature("pour", polygon([(0, 0), (40, 0), (40, 12), (16, 12), (16, 30), (0, 30)]), "L slab"),
        feature("obstacle", point(8.0, 20.0), "column", radius_m=0.25, clearance_m=0.3),
        feature("entry", point(38.0, 1.5), "ramp", heading_rad=math.pi),
    ])

    # A showroom floor whose north edge is an arc of radius 30 m (sagitta 3.9 m over 30 m).
    arc = []
    cx, cy, r = 15.0, -6.1, 30.0
    half = math.asin(15.0 / r)
    for n in range(61):
        a = math.pi / 2 + half - 2 * half * n / 60
        arc.append((cx + r * math.cos(a), cy + r * math.sin(a)))
    outer = [(0.0, 0.0), (30.0, 0.0)] + arc[::-1]
    write("curved_edge.geojson", "Showroom with a curved front", [
        feature("pour", polygon(outer), "showroom"),
        feature("obstacle", polygon(square(15.0, 10.0, 0.5)), "column", clearance_m=0.3),
        feature("entry", point(1.5, 1.5), "door", heading_rad=0.0),
    ])

    # A 2.6 m wide, 36 m long walkway along a building at 30 degrees: little wider than the
    # machine's 1.8 m reach circle.
    t = math.radians(30.0)
    u = (math.cos(t), math.sin(t))
    v = (-math.sin(t), math.cos(t))
    length, width = 36.0, 2.6
    corners = [(0, 0), (length, 0), (length, width), (0, width)]
    strip = [(5 + a * u[0] + b * v[0], 2 + a * u[1] + b * v[1]) for a, b in corners]
    write("narrow_strip.geojson", "Walkway strip 36 x 2.6 m at 30 deg", [
        feature("pour", polygon(strip), "walkway"),
        feature("entry", point(5 + 1.3 * u[0] + 1.3 * v[0], 2 + 1.3 * u[1] + 1.3 * v[1]), "end",
                heading_rad=t),
    ])

    # A parking deck: stair opening and lift shaft as blockouts (holes), drains as round
    # obstacles, an embed plate as a polygon obstacle.
    write("deck_with_holes.geojson", "Parking deck level 2, 40 x 25 m", [
        feature("pour", polygon(rect(0, 0, 40, 25),
                                [rect(6, 15, 9, 20), rect(30, 4, 32.5, 6.5)]), "deck L2"),
        feature("obstacle", point(12.0, 6.0), "drain D1", radius_m=0.15, clearance_m=0.2),
        feature("obstacle", point(20.0, 12.5), "drain D2", radius_m=0.15, clearance_m=0.2),
        feature("obstacle", point(28.0, 19.0), "drain D3", radius_m=0.15, clearance_m=0.2),
        feature("obstacle", polygon(rect(18.0, 22.0, 19.2, 22.4)), "embed plate", clearance_m=0.1),
        feature("entry", point(38.5, 1.5), "ramp", heading_rad=math.pi / 2),
        feature("exit", point(1.5, 23.5), "stair"),
    ])


if __name__ == "__main__":
    main()
