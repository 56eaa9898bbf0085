#!/usr/bin/env python3
"""Generate models/kitchen.xml and models/kitchen.annotations.yaml (MuJoCo 2.2.2).

Plain python3, standard library only. Deterministic: running it again reproduces both
files byte for byte. Run from anywhere:  python3 models/generate_kitchen.py

An ARMAR-III-like kitchen (after Grotz et al.): a 5 m x 4 m room (x 0..5, y 0..4, floor
z = 0) with an L-shaped counter along the west (x = 0) and north (y = 4) walls, a fridge,
upper cabinets, a dining table with three chairs and objects on the counters and table.
The robot (robot/armar.xml) is included at the world origin, i.e. at the room's south-west
corner; the code moves it into the room with its joints base_x / base_y / base_yaw.

Surface count: each box face, cylinder side and cap, sphere, cone side and base, plane is one
surface, minus coplanar touching faces (same outward normal) of axis-aligned boxes of ONE body,
which are merged into one surface (union-find).
"""

import math
import os

HERE = os.path.dirname(os.path.abspath(__file__))
XML_PATH = os.path.join(HERE, "kitchen.xml")
YAML_PATH = os.path.join(HERE, "kitchen.annotations.yaml")

# ----------------------------------------------------------------------------- colours
WALL = (0.93, 0.91, 0.86, 1)
FLOOR = (0.72, 0.66, 0.58, 1)
CARCASS = (0.95, 0.95, 0.93, 1)
PLINTH = (0.25, 0.25, 0.25, 1)
FRONT = (0.78, 0.62, 0.42, 1)       # light oak fronts
UPPER_FRONT = (0.96, 0.96, 0.95, 1)  # white upper doors
STEEL = (0.75, 0.76, 0.78, 1)
DARK_STEEL = (0.35, 0.36, 0.38, 1)
GRANITE = (0.22, 0.22, 0.24, 1)
GLASS = (0.08, 0.08, 0.1, 1)
FRIDGE = (0.88, 0.89, 0.9, 1)
TABLE_WOOD = (0.55, 0.38, 0.22, 1)
CHAIR_WOOD = (0.45, 0.3, 0.18, 1)


def f(x):
    """Number formatting: at most 6 decimals, no trailing zeros, no '-0'."""
    x = round(float(x), 6)
    if x == 0:
        x = 0.0
    s = "%.6f" % x
    s = s.rstrip("0").rstrip(".")
    return "0" if s in ("-0", "") else s


def fv(v):
    return " ".join(f(x) for x in v)


# ----------------------------------------------------------------------------- scene model
class Geom:
    def __init__(self, name, gtype, size, pos, rgba, euler=None, mesh=None):
        self.name, self.type, self.size, self.pos = name, gtype, size, pos
        self.rgba, self.euler, self.mesh = rgba, euler, mesh


class Body:
    def __init__(self, name, cls, pos, yaw=0.0):
        self.name, self.cls, self.pos, self.yaw = name, cls, tuple(pos), yaw
        self.geoms, self.children = [], []

    # --- geometry helpers; coordinates in this body's frame
    def box(self, part, lo, hi, rgba):
        c = tuple((a + b) / 2 for a, b in zip(lo, hi))
        s = tuple((b - a) / 2 for a, b in zip(lo, hi))
        assert min(s) > 0, (self.name, part)
        self.geoms.append(Geom("%s_%s" % (self.name, part), "box", s, c, rgba))

    def wbox(self, part, lo, hi, rgba):
        """Box given by world-frame corners (only for unrotated bodies)."""
        assert self.yaw == 0
        p = self.wpos()
        self.box(part, tuple(a - b for a, b in zip(lo, p)), tuple(a - b for a, b in zip(hi, p)), rgba)

    def cyl(self, part, r, hh, pos, rgba, euler=None):
        self.geoms.append(Geom("%s_%s" % (self.name, part), "cylinder", (r, hh), pos, rgba, euler))

    def sphere(self, part, r, pos, rgba):
        self.geoms.append(Geom("%s_%s" % (self.name, part), "sphere", (r,), pos, rgba))

    def cone(self, part, mesh, pos, rgba, euler=None):
        self.geoms.append(Geom("%s_%s" % (self.name, part), "mesh", None, pos, rgba, euler, mesh))

    def child(self, body):
        body.parent = self
        self.children.append(body)
        return body

    def wpos(self):
        p = getattr(self, "parent", None)
        if p is None:
            return self.pos
        return tuple(a + b for a, b in zip(p.wpos(), self.pos))


class Scene:
    def __init__(self):
        self.world_geoms = []   # (Geom, class)
        self.bodies = []
        self.meshes = []        # (name, r, h)

    def body(self, name, cls, pos, yaw=0.0):
        b = Body(name, cls, pos, yaw)
        self.bodies.append(b)
        return b

    def cone_mesh(self, name, r, h):
        assert name.startswith("cone")
        self.meshes.append((name, r, h))
        return name


def child_at(parent, name, cls, wpos):
    """Child body given by its world position (parents here are unrotated)."""
    pw = parent.wpos()
    return parent.child(Body(name, cls, tuple(a - b for a, b in zip(wpos, pw))))


# ----------------------------------------------------------------------------- dimensions
ROOM_X, ROOM_Y, WALL_H, WALL_T = 5.0, 4.0, 2.5, 0.1
CT_Z0, CT_Z1 = 0.86, 0.90          # countertop
CARC_Z0 = 0.10                      # carcass bottom (plinth below)
FR_Z0, FR_Z1 = 0.12, 0.84           # front panels
GAP = 0.002                         # half gap between fronts
FR_T = 0.02                         # front thickness
H_PROUD = 0.025                     # handle depth in front of a front
# north run: carcass y 3.42..4.0, fronts y 3.40..3.42, countertop y 3.38..4.0
N_CARC_Y0, N_FR_Y0, N_CT_Y0 = 3.42, 3.40, 3.38
# west run: carcass x 0..0.58, fronts x 0.58..0.60, countertop x 0..0.62, y 1.0..3.38
W_CARC_X1, W_FR_X1, W_CT_X1, W_Y0 = 0.58, 0.60, 0.62, 1.0
SINK_X0, SINK_X1, SINK_Y0, SINK_Y1, SINK_Z0 = 1.5, 2.1, 3.5, 3.9, 0.70
UP_Z0, UP_Z1, UP_DEPTH = 1.45, 2.15, 0.35


def build():
    sc = Scene()
    W = sc.world_geoms
    # ---- floor and walls (world geoms)
    W.append((Geom("floor", "plane", (ROOM_X / 2 + 0.1, ROOM_Y / 2 + 0.1, 0.1), (ROOM_X / 2, ROOM_Y / 2, 0), FLOOR), "floor"))

    def wall(name, lo, hi):
        c = tuple((a + b) / 2 for a, b in zip(lo, hi))
        s = tuple((b - a) / 2 for a, b in zip(lo, hi))
        W.append((Geom(name, "box", s, c, WALL), "wall"))
    wall("wall_north", (-WALL_T, ROOM_Y, 0), (ROOM_X + WALL_T, ROOM_Y + WALL_T, WALL_H))
    wall("wall_south", (-WALL_T, -WALL_T, 0), (ROOM_X + WALL_T, 0, WALL_H))
    wall("wall_west", (-WALL_T, 0, 0), (0, ROOM_Y, WALL_H))
    wall("wall_east", (ROOM_X, 0, 0), (ROOM_X + WALL_T, ROOM_Y, WALL_H))

    # ---- countertop: ONE body, several boxes, coplanar tops (z = 0.90), hole for the sink
    ct = sc.body("counter_top", "countertop", (1.6, 3.69, (CT_Z0 + CT_Z1) / 2))
    ct.wbox("north_left", (0, N_CT_Y0, CT_Z0), (SINK_X0, ROOM_Y, CT_Z1), GRANITE)
    ct.wbox("north_front", (SINK_X0, N_CT_Y0, CT_Z0), (SINK_X1, SINK_Y0, CT_Z1), GRANITE)
    ct.wbox("north_back", (SINK_X0, SINK_Y1, CT_Z0), (SINK_X1, ROOM_Y, CT_Z1), GRANITE)
    ct.wbox("north_right", (SINK_X1, N_CT_Y0, CT_Z0), (3.2, ROOM_Y, CT_Z1), GRANITE)
    ct.wbox("west", (0, W_Y0, CT_Z0), (W_CT_X1, N_CT_Y0, CT_Z1), GRANITE)

    # ---- sink basin (thin steel boxes under the opening) and tap
    sk = sc.body("sink", "sink", ((SINK_X0 + SINK_X1) / 2, (SINK_Y0 + SINK_Y1) / 2, SINK_Z0 + 0.01))
    t = 0.01
    sk.wbox("bottom", (SINK_X0, SINK_Y0, SINK_Z0), (SINK_X1, SINK_Y1, SINK_Z0 + 0.02), STEEL)
    sk.wbox("wall_front", (SINK_X0, SINK_Y0, SINK_Z0 + 0.02), (SINK_X1, SINK_Y0 + t, CT_Z1), STEEL)
    sk.wbox("wall_back", (SINK_X0, SINK_Y1 - t, SINK_Z0 + 0.02), (SINK_X1, SINK_Y1, CT_Z1), STEEL)
    sk.wbox("wall_left", (SINK_X0, SINK_Y0 + t, SINK_Z0 + 0.02), (SINK_X0 + t, SINK_Y1 - t, CT_Z1), STEEL)
    sk.wbox("wall_right", (SINK_X1 - t, SINK_Y0 + t, SINK_Z0 + 0.02), (SINK_X1, SINK_Y1 - t, CT_Z1), STEEL)
    tap = sc.body("tap", "tap", (1.8, 3.95, CT_Z1))
    tap.cyl("column", 0.022, 0.13, (0, 0, 0.13), STEEL)
    tap.cyl("spout", 0.013, 0.09, (0, -0.09, 0.24), STEEL, euler=(90, 0, 0))
    tap.box("lever", (-0.01, -0.07, 0.26), (0.01, 0.005, 0.275), STEEL)

    # ---- base cabinets
    handles = [0]

    def carcass(name, lo, hi, front_axis):
        """Cabinet carcass + recessed plinth. front_axis 'y-' (north run) or 'x+' (west run)."""
        b = sc.body(name, "cabinet", tuple((a + c) / 2 for a, c in zip(lo, hi)))
        b.wbox("carcass", (lo[0], lo[1], CARC_Z0), (hi[0], hi[1], CT_Z0), CARCASS)
        if front_axis == "y-":
            b.wbox("plinth", (lo[0] + 0.02, lo[1] + 0.05, 0), (hi[0] - 0.02, hi[1] - 0.02, CARC_Z0), PLINTH)
        else:
            b.wbox("plinth", (lo[0] + 0.02, lo[1] + 0.02, 0), (hi[0] - 0.05, hi[1] - 0.02, CARC_Z0), PLINTH)
        return b

    def handle_bar(parent, name, centre, along, length, front_axis, plane):
        """Box handle bar proud of a front. along: 'x','y' or 'z'; plane: coordinate of the front face."""
        hb = child_at(parent, name, "handle", centre)
        hw = 0.01
        half = {"x": hw, "y": hw, "z": hw}
        half[along] = length / 2
        if front_axis == "y-":
            lo = (centre[0] - half["x"], plane - H_PROUD, centre[2] - half["z"])
            hi = (centre[0] + half["x"], plane, centre[2] + half["z"])
        else:
            lo = (plane, centre[1] - half["y"], centre[2] - half["z"])
            hi = (plane + H_PROUD, centre[1] + half["y"], centre[2] + half["z"])
        hb.wbox("bar", lo, hi, STEEL)
        return hb

    def front(kind, name, a0, a1, z0, z1, front_axis, handle="top"):
        """Door or drawer front between a0..a1 along the run, z0..z1."""
        if front_axis == "y-":
            lo, hi = (a0 + GAP, N_FR_Y0, z0), (a1 - GAP, N_CARC_Y0, z1)
            plane = N_FR_Y0
        else:
            lo, hi = (W_CARC_X1, a0 + GAP, z0), (W_FR_X1, a1 - GAP, z1)
            plane = W_FR_X1
        b = sc.body(name, kind, tuple((p + q) / 2 for p, q in zip(lo, hi)))
        b.wbox("front", lo, hi, FRONT)
        am = (a0 + a1) / 2
        if handle == "top":          # horizontal bar near the top edge (drawers, doors)
            zc, along, ln = z1 - 0.05, ("x" if front_axis == "y-" else "y"), min(0.16, (a1 - a0) * 0.6)
            ac = am
        else:                        # vertical bar near one side edge (doors): handle = 'start'/'end'
            zc, along, ln = z1 - 0.12, "z", 0.14
            ac = a0 + 0.05 if handle == "start" else a1 - 0.05
        c = (ac, plane - H_PROUD / 2, zc) if front_axis == "y-" else (plane + H_PROUD / 2, ac, zc)
        handle_bar(b, name + "_handle", c, along, ln, front_axis, plane)
        return b

    # north run (fronts face -y), units along x
    carcass("cab_n0", (0, N_CARC_Y0, 0), (0.6, ROOM_Y, 0), "y-")          # blind corner unit
    carcass("cab_n1", (0.6, N_CARC_Y0, 0), (1.2, ROOM_Y, 0), "y-")
    front("drawer", "drawer_n1_1", 0.6, 1.2, 0.602, FR_Z1, "y-")
    front("drawer", "drawer_n1_2", 0.6, 1.2, 0.360, 0.598, "y-")
    front("drawer", "drawer_n1_3", 0.6, 1.2, FR_Z0, 0.356, "y-")
    carcass("cab_n2", (1.2, N_CARC_Y0, 0), (1.5, ROOM_Y, 0), "y-")
    front("door", "door_n2", 1.2, 1.5, FR_Z0, FR_Z1, "y-", handle="end")
    # sink unit: carcass stops under the basin
    sb = sc.body("cab_n3", "cabinet", (1.8, 3.71, 0.39))
    sb.wbox("carcass", (SINK_X0, N_CARC_Y0, CARC_Z0), (SINK_X1, ROOM_Y, 0.68), CARCASS)
    sb.wbox("plinth", (SINK_X0 + 0.02, N_CARC_Y0 + 0.05, 0), (SINK_X1 - 0.02, ROOM_Y - 0.02, CARC_Z0), PLINTH)
    front("door", "door_n3_l", 1.5, 1.8, FR_Z0, FR_Z1, "y-", handle="end")
    front("door", "door_n3_r", 1.8, 2.1, FR_Z0, FR_Z1, "y-", handle="start")
    # dishwasher
    carcass("cab_n4", (2.1, N_CARC_Y0, 0), (2.7, ROOM_Y, 0), "y-")
    dw = sc.body("dishwasher", "dishwasher", (2.4, 3.41, 0.48))
    dw.wbox("front", (2.1 + GAP, N_FR_Y0, FR_Z0), (2.7 - GAP, N_CARC_Y0, 0.76), STEEL)
    dw.wbox("panel", (2.1 + GAP, N_FR_Y0, 0.764), (2.7 - GAP, N_CARC_Y0, FR_Z1), DARK_STEEL)
    handle_bar(dw, "dishwasher_handle", (2.4, N_FR_Y0 - H_PROUD / 2, 0.72), "x", 0.4, "y-", N_FR_Y0)
    carcass("cab_n5", (2.7, N_CARC_Y0, 0), (3.2, ROOM_Y, 0), "y-")
    front("drawer", "drawer_n5", 2.7, 3.2, 0.70, FR_Z1, "y-")
    front("door", "door_n5", 2.7, 3.2, FR_Z0, 0.696, "y-", handle="start")

    # west run (fronts face +x), units along y
    carcass("cab_w1", (0, 2.82, 0), (W_CARC_X1, N_CARC_Y0, 0), "x+")
    front("drawer", "drawer_w1_1", 2.82, 3.42, 0.482, FR_Z1, "x+")
    front("drawer", "drawer_w1_2", 2.82, 3.42, FR_Z0, 0.478, "x+")
    carcass("cab_w2", (0, 2.22, 0), (W_CARC_X1, 2.82, 0), "x+")
    ov = sc.body("oven", "oven", (0.59, 2.52, 0.545))
    ov.wbox("frame", (W_CARC_X1, 2.22 + GAP, 0.25), (W_FR_X1, 2.82 - GAP, FR_Z1), DARK_STEEL)
    ov.wbox("window", (W_FR_X1, 2.30, 0.33), (W_FR_X1 + 0.005, 2.74, 0.64), GLASS)
    ov.wbox("controls", (W_FR_X1, 2.24, 0.74), (W_FR_X1 + 0.005, 2.80, 0.83), GLASS)
    for i, yk in enumerate((2.32, 2.42, 2.62, 2.72)):
        ov.cyl("knob_%d" % (i + 1), 0.016, 0.01, (W_FR_X1 + 0.015 - 0.59, yk - 2.52, 0.785 - 0.545), STEEL, euler=(0, 90, 0))
    hb = child_at(ov, "oven_handle", "handle", (0.635, 2.52, 0.69))
    hb.cyl("bar", 0.011, 0.24, (0, 0, 0), STEEL, euler=(90, 0, 0))
    hb.wbox("post_1", (W_FR_X1, 2.30, 0.682), (0.63, 2.316, 0.698), STEEL)
    hb.wbox("post_2", (W_FR_X1, 2.724, 0.682), (0.63, 2.74, 0.698), STEEL)
    front("drawer", "drawer_w2", 2.22, 2.82, FR_Z0, 0.246, "x+")
    carcass("cab_w3", (0, 1.62, 0), (W_CARC_X1, 2.22, 0), "x+")
    front("drawer", "drawer_w3", 1.62, 2.22, 0.70, FR_Z1, "x+")
    front("door", "door_w3", 1.62, 2.22, FR_Z0, 0.696, "x+", handle="end")
    carcass("cab_w4", (0, W_Y0, 0), (W_CARC_X1, 1.62, 0), "x+")
    front("door", "door_w4", W_Y0, 1.62, FR_Z0, FR_Z1, "x+", handle="end")

    # cooktop on the west countertop above the oven, hood above it
    ck = sc.body("cooktop", "cooktop", (0.31, 2.52, 0.903))
    ck.wbox("glass", (0.06, 2.24, CT_Z1), (0.56, 2.80, 0.906), GLASS)
    hd = sc.body("hood", "hood", (0.25, 2.52, 1.625))
    hd.wbox("canopy", (0, 2.22, 1.55), (0.5, 2.82, 1.70), STEEL)
    hd.wbox("chimney", (0, 2.40, 1.70), (0.25, 2.64, WALL_H), STEEL)

    # ---- upper wall cabinets (bottom 1.45, top 2.15)
    def upper(name, lo, hi, front_axis, hinge, door_from=None):
        b = sc.body(name, "cabinet", tuple((a + c) / 2 for a, c in zip(lo, hi)))
        b.wbox("carcass", lo, hi, CARCASS)
        if front_axis == "y-":
            a0, a1 = (lo[0] if door_from is None else door_from), hi[0]
            dlo, dhi, plane = (a0 + GAP, lo[1] - FR_T, lo[2] + GAP), (a1 - GAP, lo[1], hi[2] - GAP), lo[1] - FR_T
        else:
            dlo, dhi, plane = (hi[0], lo[1] + GAP, lo[2] + GAP), (hi[0] + FR_T, hi[1] - GAP, hi[2] - GAP), hi[0] + FR_T
            a0, a1 = lo[1], hi[1]
        d = sc.body(name.replace("ucab", "udoor"), "door", tuple((p + q) / 2 for p, q in zip(dlo, dhi)))
        d.wbox("front", dlo, dhi, UPPER_FRONT)
        ac = a0 + 0.05 if hinge == "right" else a1 - 0.05
        zc = lo[2] + 0.12
        c = (ac, plane - H_PROUD / 2, zc) if front_axis == "y-" else (plane + H_PROUD / 2, ac, zc)
        handle_bar(d, d.name + "_handle", c, "z", 0.14, front_axis, plane)

    uy0 = ROOM_Y - UP_DEPTH
    # corner: ucab_n1 runs into the corner (x 0..0.95), its door starts at x 0.37 (in front of ucab_w1's door)
    upper("ucab_n1", (0, uy0, UP_Z0), (0.95, ROOM_Y, UP_Z1), "y-", "left", door_from=UP_DEPTH + FR_T)
    upper("ucab_n2", (0.95, uy0, UP_Z0), (1.45, ROOM_Y, UP_Z1), "y-", "right")
    upper("ucab_n3", (2.15, uy0, UP_Z0), (2.7, ROOM_Y, UP_Z1), "y-", "left")
    upper("ucab_n4", (2.7, uy0, UP_Z0), (3.2, ROOM_Y, UP_Z1), "y-", "right")
    upper("ucab_w1", (0, 3.05, UP_Z0), (UP_DEPTH, uy0, UP_Z1), "x+", "left")
    upper("ucab_w2", (0, W_Y0, UP_Z0), (UP_DEPTH, 1.62, UP_Z1), "x+", "right")

    # ---- fridge (x 3.22..3.92, front y 3.28)
    fr = sc.body("fridge", "fridge", (3.57, 3.66, 0.95))
    fr.wbox("body", (3.22, 3.32, 0), (3.92, ROOM_Y, 1.9), FRIDGE)
    fz = sc.body("fridge_door_low", "door", (3.57, 3.3, 0.31))
    fz.wbox("front", (3.222, 3.28, 0.02), (3.918, 3.32, 0.60), FRIDGE)
    handle_bar(fz, "fridge_door_low_handle", (3.57, 3.28 - H_PROUD / 2, 0.55), "x", 0.3, "y-", 3.28)
    fu = sc.body("fridge_door_high", "door", (3.57, 3.3, 1.25))
    fu.wbox("front", (3.222, 3.28, 0.62), (3.918, 3.32, 1.88), FRIDGE)
    handle_bar(fu, "fridge_door_high_handle", (3.28, 3.28 - H_PROUD / 2, 1.05), "z", 0.4, "y-", 3.28)

    # trash bin east of the fridge
    bn = sc.body("bin", "bin", (4.4, 3.7, 0.3))
    bn.cyl("body", 0.16, 0.3, (0, 0, 0), DARK_STEEL)
    bn.cyl("lid", 0.165, 0.01, (0, 0, 0.31), STEEL)

    # ---- dining table (top 0.71..0.75) and chairs
    tb = sc.body("table", "table", (3.7, 1.0, 0.73))
    tb.wbox("top", (3.1, 0.6, 0.71), (4.3, 1.4, 0.75), TABLE_WOOD)
    for i, (x0, y0) in enumerate(((3.15, 0.65), (4.2, 0.65), (3.15, 1.3), (4.2, 1.3))):
        tb.wbox("leg_%d" % (i + 1), (x0, y0, 0), (x0 + 0.05, y0 + 0.05, 0.71), TABLE_WOOD)

    def chair(name, pos, yaw):
        """Chair facing local +x (the sitter looks along +x)."""
        c = sc.body(name, "chair", pos, yaw)
        c.box("seat", (-0.21, -0.21, 0.43), (0.21, 0.21, 0.46), CHAIR_WOOD)
        for i, (x0, y0) in enumerate(((0.165, -0.2), (0.165, 0.165))):
            c.box("leg_front_%d" % (i + 1), (x0, y0, 0), (x0 + 0.035, y0 + 0.035, 0.43), CHAIR_WOOD)
        for i, (x0, y0) in enumerate(((-0.2, -0.2), (-0.2, 0.165))):
            c.box("leg_back_%d" % (i + 1), (x0, y0, 0), (x0 + 0.035, y0 + 0.035, 0.9), CHAIR_WOOD)
        c.box("back", (-0.195, -0.165, 0.6), (-0.175, 0.165, 0.88), CHAIR_WOOD)
    chair("chair_1", (2.88, 1.0, 0), 0)
    chair("chair_2", (4.52, 1.0, 0), 180)
    chair("chair_3", (3.7, 0.38, 0), 90)

    # ---- objects
    def cup(name, x, y, z, rgba, r=0.04, hh=0.05):
        b = sc.body(name, "cup", (x, y, z + hh))
        b.cyl("body", r, hh, (0, 0, 0), rgba)

    def mug(name, x, y, z, rgba, yaw=0):
        b = sc.body(name, "cup", (x, y, z + 0.05), yaw)
        b.cyl("body", 0.04, 0.05, (0, 0, 0), rgba)
        b.box("handle", (0.038, -0.007, -0.03), (0.065, 0.007, 0.03), rgba)

    def bottle(name, x, y, z, rgba, r=0.035, hh=0.11, rn=0.013, hn=0.04):
        b = sc.body(name, "bottle", (x, y, z + hh))
        b.cyl("body", r, hh, (0, 0, 0), rgba)
        b.cyl("neck", rn, hn, (0, 0, hh + hn), rgba)

    def fruit(name, x, y, z, r, rgba):
        b = sc.body(name, "fruit", (x, y, z + r))
        b.sphere("sphere", r, (0, 0, 0), rgba)

    def box(name, x, y, z, dims, yaw, rgba, cls="box"):
        b = sc.body(name, cls, (x, y, z + dims[2] / 2), yaw)
        b.box("box", tuple(-d / 2 for d in dims), tuple(d / 2 for d in dims), rgba)

    def cone(name, x, y, z, r, h, rgba):
        b = sc.body(name, "cone", (x, y, z))   # body pos = centre of the cone's base
        b.cone("cone", sc.cone_mesh("cone_" + name, r, h), (0, 0, 0), rgba)

    def plate(name, x, y, z, r=0.12):
        b = sc.body(name, "plate", (x, y, z + 0.0075))
        b.cyl("body", r, 0.0075, (0, 0, 0), (0.97, 0.97, 0.97, 1))

    Z = CT_Z1
    # north counter, left of the sink
    box("cereal_box", 0.35, 3.86, Z, (0.19, 0.07, 0.28), 0, (0.85, 0.65, 0.1, 1))
    box("tea_box", 0.78, 3.80, Z, (0.14, 0.09, 0.07), 25, (0.2, 0.5, 0.3, 1))
    cup("cup_1", 1.02, 3.55, Z, (0.85, 0.2, 0.2, 1))
    bottle("bottle_oil", 1.3, 3.85, Z, (0.75, 0.7, 0.2, 1), r=0.03, hh=0.1, rn=0.012, hn=0.035)
    # north counter, right of the sink
    cup("cup_2", 2.25, 3.52, Z, (0.2, 0.4, 0.8, 1))
    kt = sc.body("kettle", "kettle", (2.45, 3.8, Z + 0.11))
    kt.cyl("body", 0.08, 0.11, (0, 0, 0), DARK_STEEL)
    kt.box("spout", (-0.015, -0.12, 0.0), (0.015, -0.075, 0.03), DARK_STEEL)
    kt.box("handle", (-0.012, 0.075, -0.05), (0.012, 0.1, 0.08), GLASS)
    fruit("apple_2", 2.72, 3.85, Z, 0.04, (0.75, 0.1, 0.1, 1))
    fruit("lemon_1", 2.62, 3.93, Z, 0.03, (0.95, 0.9, 0.2, 1))
    cone("funnel_1", 2.78, 3.55, Z, 0.07, 0.11, (0.9, 0.4, 0.1, 1))
    box("cracker_box", 2.97, 3.56, Z, (0.06, 0.2, 0.14), 0, (0.8, 0.2, 0.15, 1))
    bottle("bottle_wine", 3.07, 3.86, Z, (0.15, 0.3, 0.15, 1), r=0.037, hh=0.12, rn=0.014, hn=0.05)
    # west counter
    bottle("bottle_vinegar", 0.14, 3.12, Z, (0.6, 0.45, 0.3, 1))
    mug("mug_1", 0.42, 3.0, Z, (0.3, 0.6, 0.7, 1), yaw=200)
    pot = sc.body("pot", "pot", (0.2, 2.38, 0.906 + 0.07))
    pot.cyl("body", 0.1, 0.07, (0, 0, 0), STEEL)
    pot.box("handle_1", (-0.02, 0.098, 0.04), (0.02, 0.14, 0.055), GLASS)
    pot.box("handle_2", (-0.02, -0.14, 0.04), (0.02, -0.098, 0.055), GLASS)
    box("cutting_board", 0.34, 1.92, Z, (0.28, 0.40, 0.02), 0, (0.8, 0.65, 0.45, 1), cls="board")
    fruit("apple_3", 0.30, 1.86, Z + 0.02, 0.04, (0.55, 0.75, 0.2, 1))
    fruit("orange_2", 0.42, 2.0, Z + 0.02, 0.042, (0.95, 0.55, 0.1, 1))
    box("spice_box", 0.12, 1.55, Z, (0.06, 0.06, 0.1), 10, (0.6, 0.2, 0.5, 1))
    cone("funnel_2", 0.32, 1.28, Z, 0.06, 0.09, (0.2, 0.6, 0.9, 1))
    # dining table (top at 0.75)
    T = 0.75
    plate("plate_1", 3.45, 1.0, T)
    plate("plate_2", 3.95, 1.0, T)
    fruit("apple_1", 3.46, 1.04, T + 0.015, 0.04, (0.8, 0.15, 0.1, 1))
    fruit("orange_1", 3.40, 0.94, T + 0.015, 0.042, (0.95, 0.55, 0.1, 1))
    cup("cup_3", 3.65, 1.27, T, (0.95, 0.95, 0.9, 1))
    cup("cup_4", 3.95, 0.72, T, (0.9, 0.8, 0.3, 1), r=0.035, hh=0.045)
    bottle("bottle_water", 3.8, 0.8, T, (0.55, 0.75, 0.9, 1), r=0.04, hh=0.12, rn=0.015, hn=0.04)
    box("milk_box", 3.62, 0.74, T, (0.07, 0.07, 0.2), 15, (0.95, 0.95, 1.0, 1))
    box("cookie_box", 4.17, 0.76, T, (0.16, 0.1, 0.05), -20, (0.5, 0.3, 0.15, 1))
    cone("party_hat_1", 4.1, 1.24, T, 0.07, 0.18, (0.9, 0.2, 0.6, 1))
    return sc


# ----------------------------------------------------------------------------- counting
def surface_count(sc):
    total = 0
    merged = 0

    def per_geom(g):
        if g.type == "box":
            return 6
        if g.type == "cylinder":
            return 3
        if g.type in ("sphere", "plane"):
            return 1
        if g.type == "mesh" and g.mesh.startswith("cone"):
            return 2
        raise ValueError(g.type)

    for g, _ in sc.world_geoms:
        total += per_geom(g)

    def all_bodies(bs):
        for b in bs:
            yield b
            for x in all_bodies(b.children):
                yield x

    for b in all_bodies(sc.bodies):
        faces = []
        for g in b.geoms:
            total += per_geom(g)
            if g.type != "box" or g.euler is not None:
                continue
            for a in range(3):
                for s in (-1, 1):
                    c = g.pos[a] + s * g.size[a]
                    o = [k for k in range(3) if k != a]
                    rect = [(g.pos[k] - g.size[k], g.pos[k] + g.size[k]) for k in o]
                    faces.append((a, s, c, rect))
        parent = list(range(len(faces)))

        def find(i):
            while parent[i] != i:
                parent[i] = parent[parent[i]]
                i = parent[i]
            return i
        for i in range(len(faces)):
            for j in range(i + 1, len(faces)):
                fi, fj = faces[i], faces[j]
                if fi[0] != fj[0] or fi[1] != fj[1] or abs(fi[2] - fj[2]) > 1e-9:
                    continue
                if all(ri[0] <= rj[1] + 1e-9 and rj[0] <= ri[1] + 1e-9 for ri, rj in zip(fi[3], fj[3])):
                    a, b2 = find(i), find(j)
                    if a != b2:
                        parent[a] = b2
                        merged += 1
    return total - merged, merged


# ----------------------------------------------------------------------------- writing
def geom_xml(g, ind):
    a = ['name="%s"' % g.name, 'type="%s"' % g.type]
    if g.mesh:
        a.append('mesh="%s"' % g.mesh)
    else:
        a.append('size="%s"' % fv(g.size))
    a.append('pos="%s"' % fv(g.pos))
    if g.euler is not None:
        a.append('euler="%s"' % fv(g.euler))
    a += ['contype="0"', 'conaffinity="0"', 'rgba="%s"' % fv(g.rgba)]
    return "%s<geom %s/>\n" % (ind, " ".join(a))


def body_xml(b, ind):
    attrs = 'name="%s" pos="%s"' % (b.name, fv(b.pos))
    if b.yaw:
        attrs += ' euler="0 0 %s"' % f(b.yaw)
    s = "%s<body %s>\n" % (ind, attrs)
    for g in b.geoms:
        s += geom_xml(g, ind + "  ")
    for c in b.children:
        s += body_xml(c, ind + "  ")
    return s + "%s</body>\n" % ind


HEADER = """<!--
  GENERATED by models/generate_kitchen.py - do not edit by hand; edit the generator and rerun it.
  ARMAR-III-like kitchen (after Grotz et al.), MuJoCo 2.2.2. Units: metres, angles: degrees.

  ROOM: x 0..5, y 0..4, floor z = 0 (plane geom "floor"); walls 0.1 m thick OUTSIDE the room
    (wall_west x -0.1..0, wall_east x 5..5.1, wall_south y -0.1..0, wall_north y 4..4.1), 2.5 m high.
  L-SHAPED COUNTER (height 0.90 incl. 4 cm countertop, carcass depth 0.58 + 2 cm fronts):
    north run along wall_north: x 0..3.2, carcass y 3.42..4.0, fronts y 3.40..3.42, countertop
      y 3.38..4.0; units (x): 0..0.6 blind corner, 0.6..1.2 three drawers, 1.2..1.5 door,
      1.5..2.1 sink unit (basin x 1.5..2.1, y 3.5..3.9, bottom z 0.70; tap at (1.8, 3.95)),
      2.1..2.7 dishwasher, 2.7..3.2 drawer + door.
    west run along wall_west: y 1.0..3.42, carcass x 0..0.58, fronts x 0.58..0.60, countertop
      x 0..0.62, y 1.0..3.38; units (y): 2.82..3.42 two drawers, 2.22..2.82 oven (+ drawer;
      cooktop on the countertop, hood above at z 1.55..1.70), 1.62..2.22 drawer + door, 1.0..1.62 door.
    countertop = ONE body "counter_top" (5 boxes, tops coplanar at z = 0.90).
  UPPER CABINETS (z 1.45..2.15, depth 0.35): north x 0..1.45 and 2.15..3.2; west (x 0..0.35)
    y 1.0..1.62 and 3.05..3.65.
  FRIDGE: x 3.22..3.92, y 3.28..4.0 (front incl. doors at y 3.28), height 1.9. Bin at (4.4, 3.7).
  DINING TABLE: top x 3.1..4.3, y 0.6..1.4, z 0.75; chairs at (2.88, 1.0) facing +x, (4.52, 1.0)
    facing -x, (3.7, 0.38) facing +y.
  FREE FLOOR for the robot base (radius 0.4; numbers are for the base CENTRE):
    corridor A: x = 1.7, y 0.8..2.3 (1.1 m in front of the west counter, front at x 0.6);
    corridor B: y = 2.3, x 1.7..4.2 (1.08 m in front of the north countertop edge y 3.38,
      0.98 m in front of the fridge); any base centre in x 1.15..2.15 x y 0.5..2.8 or in
      x 1.15..4.5 x y 1.9..2.75 keeps >= 0.1 m clearance (checked on geom bounding boxes).
    Suggested views: (1.7, 2.3) yaw 90 -> sink/north counter; (1.7, 2.3) yaw 180 -> cooktop/west
    counter; (1.7, 1.6) yaw 180 -> west counter; (2.6, 2.3) yaw 90 -> dishwasher/fridge;
    (2.0, 2.3) yaw -37 -> table. neck_pitch 30..40 looks at counter/table tops.
  ROBOT: robot/armar.xml is included at the world origin (room's south-west corner); the code
    sets base_x / base_y / base_yaw to put it on the free floor (qpos = 0 is NOT a valid pose:
    the base overlaps the corner walls; nothing collides, contype = conaffinity = 0 everywhere).
  CONES: mesh "cone_<body>", vertex 0 = apex (0,0,h), then 48 base-ring vertices at z = 0; the
    geom sits at pos 0 of a body whose pos is the centre of the cone's base (on its support).
    MuJoCo re-centres the mesh at its centre of mass, so geom_xpos is h/4 ABOVE the base, and
    rotates it to its principal axes: m->mesh_vert is in that frame (vertex order is kept, vertex 0
    is still the apex), and for flat cones (h < ~1.7 r) the cone axis is the mesh's local x, not z.
    Always map mesh_vert through geom_xpos / geom_xmat.
-->
"""


def write():
    sc = build()
    names = set()
    ann = []
    out = [HEADER, '<mujoco model="kitchen">\n',
           '  <compiler angle="degree"/>\n',
           '  <statistic extent="6" center="2.5 2 1"/>\n',
           '  <visual>\n    <global offwidth="640" offheight="480"/>\n'
           '    <quality offsamples="0" shadowsize="0"/>\n  </visual>\n',
           '  <asset>\n']
    for name, r, h in sc.meshes:
        v = [(0.0, 0.0, h)] + [(r * math.cos(2 * math.pi * i / 48), r * math.sin(2 * math.pi * i / 48), 0.0)
                               for i in range(48)]
        out.append('    <mesh name="%s" vertex="%s"/>\n' % (name, " ".join(fv(p) for p in v)))
    out.append('  </asset>\n  <worldbody>\n')
    out.append('    <light name="light_ceiling_1" pos="1.5 2 2.45" dir="0 0 -1" diffuse="0.5 0.5 0.5" specular="0.1 0.1 0.1"/>\n')
    out.append('    <light name="light_ceiling_2" pos="3.5 2 2.45" dir="0 0 -1" diffuse="0.5 0.5 0.5" specular="0.1 0.1 0.1"/>\n')
    out.append('    <light name="light_sun" pos="2.5 2 5" dir="-0.3 0.4 -1" directional="true" diffuse="0.25 0.25 0.25" specular="0 0 0"/>\n')
    for g, cls in sc.world_geoms:
        out.append(geom_xml(g, "    "))
        ann.append((g.name, cls))

    def collect(b):
        ann.append((b.name, b.cls))
        for c in b.children:
            collect(c)
    for b in sc.bodies:
        out.append(body_xml(b, "    "))
        collect(b)
    out.append('    <!-- robot at the world origin; moved by base_x / base_y / base_yaw -->\n')
    out.append('    <include file="robot/armar.xml"/>\n  </worldbody>\n</mujoco>\n')

    # unique names
    for n, _ in ann:
        assert n not in names, n
        names.add(n)

    def geoms(bs):
        for b in bs:
            for g in b.geoms:
                yield g
            for g in geoms(b.children):
                yield g
    gn = [g.name for g, _ in sc.world_geoms] + [g.name for g in geoms(sc.bodies)]
    assert len(gn) == len(set(gn)), "duplicate geom names"

    yaml = ["# Semantic annotation of kitchen.xml: object name -> class. Keys are MuJoCo body names;\n",
            "# geoms attached directly to the world body are keyed by their geom name.\n",
            "# GENERATED by models/generate_kitchen.py.\n",
            "objects:\n"]
    for n, c in ann:
        yaml.append("  %s: {class: %s}\n" % (n, c))

    with open(XML_PATH, "w", newline="\n") as fh:
        fh.write("".join(out))
    with open(YAML_PATH, "w", newline="\n") as fh:
        fh.write("".join(yaml))
    nsurf, nmerged = surface_count(sc)
    print("wrote %s and %s" % (os.path.relpath(XML_PATH), os.path.relpath(YAML_PATH)))
    print("geoms: %d, cone meshes: %d" % (len(gn), len(sc.meshes)))
    print("annotated objects: %d" % len(ann))
    print("surfaces: %d (after %d merges of coplanar touching box faces within a body)" % (nsurf, nmerged))


if __name__ == "__main__":
    write()
