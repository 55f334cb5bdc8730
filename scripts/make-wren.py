#!/usr/bin/env python3
"""Writes wren, the second robot: a wheel biped of ours in the style of a CAD export.

    python3 scripts/make-wren.py [--detail K] [--out DIR]

DIR (default assets/robots/wren_description) gets urdf/wren.urdf and meshes/: binary STL parts
named as SolidWorks' exporter names them (base_link.STL, ...) and referenced as
package://wren_description/meshes/..., and one ASCII STL (imu_board.stl) referenced by a
relative path. --detail multiplies each part's subdivisions (1: about 40k triangles; 2.3: about
200k, the window benchmark's robot, scripts/bench-window.sh).

What makes it a CAD export (issue 24's list): eighteen links, eleven joints fixed (motor
stators, a battery, a lid, a camera, an IMU board of 10 g, a contact frame with no inertial, the
tires); hip, knee and wheel joints turning about z in frames turned by rpy="-pi/2 0 0", +z on the left and -z on the right; a zero pose with
the thigh pointing forward and down and the calf back (the legs bent, the wheels not under the
CoM); link CoMs off the links' axes with products of inertia; a hub and a tire merged by a fixed
joint, the tire's collision cylinder the contact; wheel limits "0 0"; 8.9 kg, 8 cm wheels, 12 N m
hip and knee motors and 3 N m wheel motors. Its masses and joints are tests/fixtures/cad-biped's
with the fixed parts added, so its model parameters can be computed by hand (tests).

Deterministic: the same arguments write the same bytes.
"""

import argparse
import math
import os
import struct

HALF_PI = "1.5707963267948966"


def grid(n_u, n_v, point):
    """Two triangles for each cell of an n_u x n_v grid of `point(i, j)` (counter-clockwise
    where point's u x v points outward)."""
    tris = []
    for i in range(n_u):
        for j in range(n_v):
            p00, p10 = point(i, j), point(i + 1, j)
            p11, p01 = point(i + 1, j + 1), point(i, j + 1)
            tris.append((p00, p10, p11))
            tris.append((p00, p11, p01))
    return tris


def rounded_box(half, radius, n):
    """Triangles of a box of half extents `half` with edges rounded by `radius`, each face an
    n x n grid (counter-clockwise seen from outside)."""
    inner = [h - radius for h in half]
    tris = []
    # each face: the axis it faces along, its sign, and two in-plane axes (u x v = outward)
    for axis in range(3):
        for sign in (1.0, -1.0):
            u, v = (axis + 1) % 3, (axis + 2) % 3
            if sign < 0:
                u, v = v, u

            def point(a, b):
                q = [0.0, 0.0, 0.0]
                q[axis] = sign * half[axis]
                q[u] = (2.0 * a / n - 1.0) * half[u]
                q[v] = (2.0 * b / n - 1.0) * half[v]
                c = [max(-inner[k], min(inner[k], q[k])) for k in range(3)]
                d = [q[k] - c[k] for k in range(3)]
                length = math.sqrt(sum(x * x for x in d)) or 1.0
                return tuple(c[k] + radius * d[k] / length for k in range(3))

            tris += grid(n, n, point)
    return tris


def cylinder(radius, length, segments, z0=None):
    """A closed cylinder about z, from z0 (default -length/2) to z0 + length."""
    z0 = -length / 2 if z0 is None else z0
    z1 = z0 + length
    tris = []
    for k in range(segments):
        a0, a1 = 2 * math.pi * k / segments, 2 * math.pi * (k + 1) / segments
        p0 = (radius * math.cos(a0), radius * math.sin(a0))
        p1 = (radius * math.cos(a1), radius * math.sin(a1))
        b0, b1 = (p0[0], p0[1], z0), (p1[0], p1[1], z0)
        t0, t1 = (p0[0], p0[1], z1), (p1[0], p1[1], z1)
        tris.append((b0, b1, t1))
        tris.append((b0, t1, t0))
        tris.append(((0.0, 0.0, z1), t0, t1))
        tris.append(((0.0, 0.0, z0), b1, b0))
    return tris


def torus(major, minor, n_major, n_minor):
    """A torus about z: a tire."""

    def point(i, j):
        a = 2 * math.pi * i / n_major
        b = 2 * math.pi * j / n_minor
        r = major + minor * math.cos(b)
        return (r * math.cos(a), r * math.sin(a), minor * math.sin(b))

    return grid(n_major, n_minor, point)


def moved(tris, rot_z=0.0, offset=(0.0, 0.0, 0.0)):
    """Triangles turned about z by rot_z, then moved by offset."""
    c, s = math.cos(rot_z), math.sin(rot_z)

    def f(p):
        return (c * p[0] - s * p[1] + offset[0], s * p[0] + c * p[1] + offset[1], p[2] + offset[2])

    return [tuple(f(p) for p in t) for t in tris]


def bar(to, width, thickness, z, n):
    """A link's body in its joint frame: a rounded bar from the origin to `to` (x, y), lying in
    the frame's xy plane (the leg's plane: these frames have y down the leg) at lateral z."""
    length = math.hypot(to[0], to[1])
    box = rounded_box((length / 2 + width / 2, width / 2, thickness / 2), min(width, thickness) * 0.45, n)
    angle = math.atan2(to[1], to[0])
    return moved(box, angle, (to[0] / 2, to[1] / 2, z))


def hub(radius, length, segments, spokes):
    """A wheel's hub about z: an axle boss, a rim disc and spokes from the middle outwards."""
    tris = cylinder(radius * 0.35, length, segments)
    tris += cylinder(radius, length * 0.25, segments, z0=length * 0.25)
    for k in range(spokes):
        a = 2 * math.pi * k / spokes
        spoke = rounded_box((radius * 0.5, 0.006, length * 0.2), 0.002, 3)
        tris += moved(spoke, a, (radius * 0.5 * math.cos(a), radius * 0.5 * math.sin(a), 0.0))
    return tris


def normal(t):
    (ax, ay, az), (bx, by, bz), (cx, cy, cz) = t
    ux, uy, uz = bx - ax, by - ay, bz - az
    vx, vy, vz = cx - ax, cy - ay, cz - az
    n = (uy * vz - uz * vy, uz * vx - ux * vz, ux * vy - uy * vx)
    length = math.sqrt(sum(x * x for x in n)) or 1.0
    return tuple(x / length for x in n)


def write_binary_stl(path, name, tris):
    with open(path, "wb") as f:
        header = ("wren " + name + " (scripts/make-wren.py)").encode()[:80]
        f.write(header.ljust(80, b" "))
        f.write(struct.pack("<I", len(tris)))
        for t in tris:
            # the exporter's habit this mimics: normals written as zero, the winding is right
            f.write(struct.pack("<3f", 0.0, 0.0, 0.0))
            for p in t:
                f.write(struct.pack("<3f", *p))
            f.write(b"\0\0")


def write_ascii_stl(path, name, tris):
    with open(path, "w") as f:
        f.write(f"solid {name}\n")
        for t in tris:
            n = normal(t)
            f.write(f"  facet normal {n[0]:.6e} {n[1]:.6e} {n[2]:.6e}\n    outer loop\n")
            for p in t:
                f.write(f"      vertex {p[0]:.6e} {p[1]:.6e} {p[2]:.6e}\n")
            f.write("    endloop\n  endfacet\n")
        f.write(f"endsolid {name}\n")


def parts(detail):
    d = lambda n: max(2, int(round(n * detail)))
    return {
        # the shell about the base's collision box (0.22 x 0.2 x 0.12 at z 0.05)
        "base_link": moved(rounded_box((0.11, 0.10, 0.06), 0.025, d(30)), 0.0, (0.0, 0.0, 0.05)),
        "lid": rounded_box((0.10, 0.09, 0.006), 0.005, d(18)),
        "battery": rounded_box((0.07, 0.05, 0.02), 0.006, d(10)),
        "camera": rounded_box((0.015, 0.035, 0.015), 0.006, d(8)),
        "hip_motor": cylinder(0.038, 0.045, d(40)),
        "knee_motor": cylinder(0.03, 0.04, d(36)),
        "thigh": bar((0.12, 0.16), 0.04, 0.018, 0.0, d(16)),
        "calf": bar((-0.12, 0.16), 0.032, 0.014, 0.0, d(16)),
        "hub": hub(0.06, 0.03, d(40), 5),
        "tire": torus(0.0625, 0.0175, d(96), d(24)),
    }


def urdf_text():
    def inertial(xyz, mass, ixx, ixy, ixz, iyy, iyz, izz, rpy="0 0 0"):
        return (
            f'    <inertial><origin xyz="{xyz}" rpy="{rpy}"/><mass value="{mass}"/>\n'
            f'      <inertia ixx="{ixx}" ixy="{ixy}" ixz="{ixz}" iyy="{iyy}" iyz="{iyz}" izz="{izz}"/></inertial>\n'
        )

    def visual(mesh, material, xyz="0 0 0", rpy="0 0 0", relative=False):
        filename = f"../meshes/{mesh}" if relative else f"package://wren_description/meshes/{mesh}"
        return (
            f'    <visual><origin xyz="{xyz}" rpy="{rpy}"/><geometry><mesh filename="{filename}"/></geometry>'
            f'<material name="{material}"/></visual>\n'
        )

    out = ['<?xml version="1.0"?>\n']
    out.append(
        "<!-- wren: a wheel biped of wlr-studio's in the style of a CAD export (not a robot anyone\n"
        "     built). Written by scripts/make-wren.py; edit that, not this. -->\n"
    )
    out.append('<robot name="wren">\n')
    for name, rgba in [
        ("shell", "0.20 0.33 0.55 1"),
        ("aluminium", "0.78 0.79 0.81 1"),
        ("rubber", "0.08 0.08 0.09 1"),
        ("motor", "0.25 0.26 0.28 1"),
        ("accent", "0.95 0.55 0.10 1"),
    ]:
        out.append(f'  <material name="{name}"><color rgba="{rgba}"/></material>\n')
    out.append('  <link name="base_link">\n')
    out.append(inertial("0.01 0 0.04", 4.2, 0.021, 0.0004, -0.0011, 0.018, 0.0002, 0.026, rpy="0 0.1 0"))
    out.append(visual("base_link.STL", "shell"))
    out.append('    <collision><origin xyz="0 0 0.05"/><geometry><box size="0.22 0.2 0.12"/></geometry></collision>\n')
    out.append("  </link>\n")
    fixed_on_base = [
        ("battery", "0 0 0.1", "0 0 0", inertial("-0.02 0 0.02", 0.9, 0.0009, 0, 0, 0.0012, 0, 0.0015), "battery.STL", "motor", "-0.02 0 0.02"),
        ("lid", "0 0 0.116", "0 0 0", inertial("0 0 0", 0.2, 0.00014, 0, 0, 0.00017, 0, 0.0003), "lid.STL", "accent", "0 0 0"),
        ("camera_link", "0.115 0 0.06", "0 0 0", inertial("0 0 0", 0.08, 0.00002, 0, 0, 0.00001, 0, 0.00002), "camera.STL", "motor", "0 0 0"),
    ]
    for name, xyz, rpy, inert, mesh, material, at in fixed_on_base:
        out.append(f'  <link name="{name}">\n{inert}{visual(mesh, material, xyz=at)}  </link>\n')
        out.append(
            f'  <joint name="{name}_fix" type="fixed"><parent link="base_link"/><child link="{name}"/>'
            f'<origin xyz="{xyz}" rpy="{rpy}"/></joint>\n'
        )
    # the IMU board: 10 g, its mesh ASCII STL by a relative path
    out.append('  <link name="imu_board">\n')
    out.append(inertial("0 0 0", 0.01, 0.000001, 0, 0, 0.000001, 0, 0.000002))
    out.append(visual("imu_board.stl", "accent", relative=True))
    out.append("  </link>\n")
    out.append(
        '  <joint name="imu_fix" type="fixed"><parent link="lid"/><child link="imu_board"/><origin xyz="0.03 0 0.008"/></joint>\n'
    )
    # a contact frame, as exporters add: no inertial, no geometry
    out.append('  <link name="base_footprint"/>\n')
    out.append(
        '  <joint name="footprint_fix" type="fixed"><parent link="base_link"/><child link="base_footprint"/><origin xyz="0 0 -0.3"/></joint>\n'
    )
    for side, y, s, lat in [("l", "0.12", "", -1.0), ("r", "-0.12", "-", 1.0)]:
        # lateral offsets of the drawn parts in the legs' frames (z is the robot's left):
        # thigh and calf inboard of the wheel
        zt, zc = f"{0.075 * lat:.3f}", f"{0.045 * lat:.3f}"
        sy = 1 if side == "l" else -1
        out.append(f'  <link name="hip_motor_{side}">\n')
        out.append(inertial("0 0 0", 0.3, 0.00012, 0, 0, 0.00012, 0, 0.0002))
        out.append(visual("hip_motor.STL", "motor", xyz=f"0 0 {0.095 * lat:.3f}"))
        out.append("  </link>\n")
        out.append(
            f'  <joint name="hip_motor_{side}_fix" type="fixed"><parent link="base_link"/><child link="hip_motor_{side}"/>'
            f'<origin xyz="0 {y} -0.03" rpy="-{HALF_PI} 0 0"/></joint>\n'
        )
        out.append(f'  <link name="thigh_{side}">\n')
        out.append(inertial(f"0.05 0.09 {0.01 * sy}", 0.45, 0.0011, 0.0002, 0, 0.0006, 0, 0.0014))
        out.append(visual("thigh.STL", "aluminium", xyz=f"0 0 {zt}"))
        out.append("  </link>\n")
        out.append(f'  <link name="knee_motor_{side}">\n')
        out.append(inertial("0 0 0", 0.2, 0.00006, 0, 0, 0.00006, 0, 0.0001))
        out.append(visual("knee_motor.STL", "motor", xyz=f"0 0 {0.06 * lat:.3f}"))
        out.append("  </link>\n")
        out.append(
            f'  <joint name="knee_motor_{side}_fix" type="fixed"><parent link="thigh_{side}"/><child link="knee_motor_{side}"/>'
            f'<origin xyz="0.12 0.16 0"/></joint>\n'
        )
        out.append(f'  <link name="calf_{side}">\n')
        out.append(inertial(f"-0.07 0.07 {-0.005 * sy}", 0.3, 0.0007, -0.0001, 0, 0.0004, 0, 0.0009))
        out.append(visual("calf.STL", "aluminium", xyz=f"0 0 {zc}"))
        out.append("  </link>\n")
        out.append(f'  <link name="wheel_{side}">\n')
        out.append(inertial("0 0 0", 0.35, 0.0004, 0, 0, 0.0004, 0, 0.0007))
        out.append(visual("hub.STL", "accent"))
        out.append('    <collision><geometry><cylinder radius="0.06" length="0.03"/></geometry></collision>\n')
        out.append("  </link>\n")
        out.append(f'  <link name="tire_{side}">\n')
        out.append(inertial("0 0 0", 0.15, 0.0002, 0, 0, 0.0002, 0, 0.0005))
        out.append(visual("tire.STL", "rubber"))
        out.append('    <collision><geometry><cylinder radius="0.08" length="0.035"/></geometry></collision>\n')
        out.append("  </link>\n")
        lo_h, hi_h = ("-1.2", "0.8") if side == "l" else ("-0.8", "1.2")
        lo_k, hi_k = ("-2.5", "0.2") if side == "l" else ("-0.2", "2.5")
        out.append(
            f'  <joint name="{side}_hip_joint" type="revolute"><parent link="base_link"/><child link="thigh_{side}"/>\n'
            f'    <origin xyz="0 {y} -0.03" rpy="-{HALF_PI} 0 0"/><axis xyz="0 0 {s}1"/>\n'
            f'    <limit lower="{lo_h}" upper="{hi_h}" effort="12" velocity="20"/></joint>\n'
        )
        out.append(
            f'  <joint name="{side}_knee_joint" type="revolute"><parent link="thigh_{side}"/><child link="calf_{side}"/>\n'
            f'    <origin xyz="0.12 0.16 0"/><axis xyz="0 0 {s}1"/>\n'
            f'    <limit lower="{lo_k}" upper="{hi_k}" effort="12" velocity="20"/></joint>\n'
        )
        out.append(
            f'  <joint name="{side}_wheel_joint" type="revolute"><parent link="calf_{side}"/><child link="wheel_{side}"/>\n'
            f'    <origin xyz="-0.12 0.16 0"/><axis xyz="0 0 {s}1"/>\n'
            f'    <limit lower="0" upper="0" effort="3" velocity="40"/></joint>\n'
        )
        out.append(
            f'  <joint name="{side}_tire_fix" type="fixed"><parent link="wheel_{side}"/><child link="tire_{side}"/></joint>\n'
        )
    out.append("</robot>\n")
    return "".join(out)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--detail", type=float, default=1.0)
    here = os.path.dirname(os.path.abspath(__file__))
    ap.add_argument("--out", default=os.path.join(here, "..", "assets", "robots", "wren_description"))
    args = ap.parse_args()
    meshes = os.path.join(args.out, "meshes")
    os.makedirs(meshes, exist_ok=True)
    os.makedirs(os.path.join(args.out, "urdf"), exist_ok=True)
    total = 0
    counts = {"base_link": 1, "lid": 1, "battery": 1, "camera": 1, "hip_motor": 2, "knee_motor": 2, "thigh": 2, "calf": 2, "hub": 2, "tire": 2}
    for name, tris in parts(args.detail).items():
        write_binary_stl(os.path.join(meshes, name + ".STL"), name, tris)
        total += counts[name] * len(tris)
    imu = rounded_box((0.02, 0.015, 0.002), 0.0015, 3)
    write_ascii_stl(os.path.join(meshes, "imu_board.stl"), "imu_board", imu)
    total += len(imu)
    with open(os.path.join(args.out, "urdf", "wren.urdf"), "w") as f:
        f.write(urdf_text())
    print(f"wrote {args.out}: {total} triangles drawn")


if __name__ == "__main__":
    main()
