#!/usr/bin/python3
"""Writes data/fetch_mujoco.xml, the MuJoCo model of the Fetch that the `mujoco` plant
steps (docs/physics.md), from the project's own robot description.

Kinematics: the chain of data/fetch.urdf from base_link to gripper_link, with the
locked joints folded at their default positions (robot.locked: torso_lift_joint at 0),
exactly as uampc's kinematics read it; the end-effector site sits at the tip frame.
Dynamics: the numbers of the table below (mass, centre of mass, inertia about the centre
of mass, joint damping, effort limit) are those of the official Fetch description; the
servo gains are derived from them (see `servo_gain`).

Usage: scripts/fetch_mjcf.py [--urdf data/fetch.urdf] [--out data/fetch_mujoco.xml]
       scripts/fetch_mjcf.py --check   (exit 1 when the shipped file is not what this writes)
Standard library only.
"""

import argparse
import math
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

ROOT, TIP = "base_link", "gripper_link"
LOCKED = {"torso_lift_joint": 0.0}  # uampc's default robot.locked

# Per link: mass (kg), centre of mass (m, link frame), inertia about it
# (ixx, iyy, izz, ixy, ixz, iyz in kg m^2, link frame). The Fetch's published values.
LINKS = {
    "base_link": (70.1294, (-0.0036, 0.0, 0.0014), (1.225, 1.2853, 0.987, 0.0099, 0.0062, -0.0034)),
    "torso_lift_link": (10.7796, (-0.0013, -0.0009, 0.2935), (0.3354, 0.3354, 0.0954, 0.0, -0.0162, -0.0006)),
    "shoulder_pan_link": (2.5587, (0.0927, -0.0056, 0.0564), (0.0043, 0.0087, 0.0087, -0.0001, 0.001, -0.0001)),
    "shoulder_lift_link": (2.6615, (0.1432, 0.0072, -0.0001), (0.0028, 0.0111, 0.0112, -0.0021, 0.0, 0.0)),
    "upperarm_roll_link": (2.3311, (0.1165, 0.0014, 0.0), (0.0019, 0.0045, 0.0047, -0.0001, 0.0, 0.0)),
    "elbow_flex_link": (2.1299, (0.1279, 0.0073, 0.0), (0.0024, 0.0082, 0.0084, -0.0016, 0.0, 0.0)),
    "forearm_roll_link": (1.6563, (0.1097, -0.0266, 0.0), (0.0016, 0.003, 0.0035, -0.0003, 0.0, 0.0)),
    "wrist_flex_link": (1.725, (0.0882, 0.0009, -0.0001), (0.0018, 0.0042, 0.0042, -0.0001, 0.0, 0.0)),
    "wrist_roll_link": (0.1354, (0.0095, 0.0004, -0.0002), (0.0001, 0.0001, 0.0001, 0.0, 0.0, 0.0)),
    "gripper_link": (1.5175, (-0.09, -0.0001, -0.0017), (0.0013, 0.0019, 0.0024, 0.0, 0.0, 0.0)),
}
# The two drive wheels, welded to the base (their spin is not simulated): mass, position
# in base_link, inertia (ixx, iyy, izz).
WHEEL_MASS, WHEEL_INERTIA = 4.3542, (0.0045, 0.005, 0.0045)
WHEELS = {"r_wheel_link": (0.0012914, -0.18738, 0.055325), "l_wheel_link": (0.0012914, 0.18738, 0.055325)}
WHEEL_EFFORT = 8.85   # N m per wheel
WHEEL_RADIUS = 0.0605  # m (design/model.md)
TRACK_WIDTH = 0.37476  # m, robot.track_width
LATERAL_FRICTION = 1.0  # friction coefficient that bounds the force holding the base against sliding sideways

# Per arm joint: viscous damping (N m s/rad) and effort limit (N m).
JOINTS = {
    "shoulder_pan_joint": (1.0, 33.82),
    "shoulder_lift_joint": (1.0, 131.76),
    "upperarm_roll_joint": (5.0, 76.94),
    "elbow_flex_joint": (1.0, 66.18),
    "forearm_roll_joint": (5.0, 29.35),
    "wrist_flex_joint": (1.0, 25.7),
    "wrist_roll_joint": (5.0, 7.36),
}

# Servo gains: each velocity servo's kv is its force limit divided by this velocity error
# (rad/s, or m/s for the base), so that every servo spends its whole effort when it lags
# its command by 0.1 and saturates beyond (the plant's servo_gain scales every kv).
SATURATION_ERROR = 0.1
GRAVITY = 9.81


def num(x):
    """Shortest text that reads back as the same double; integers without '.0'."""
    x = float(x) + 0.0  # no "-0"
    return str(int(x)) if x.is_integer() and abs(x) < 1e15 else repr(x)


def nums(v):
    return " ".join(num(x) for x in v)


def rpy_quat(r, p, y):
    """URDF rpy (R = Rz(y) Ry(p) Rx(r)) as a unit quaternion (w, x, y, z)."""
    cr, sr = math.cos(r / 2), math.sin(r / 2)
    cp, sp = math.cos(p / 2), math.sin(p / 2)
    cy, sy = math.cos(y / 2), math.sin(y / 2)
    return (cr * cp * cy + sr * sp * sy, sr * cp * cy - cr * sp * sy,
            cr * sp * cy + sr * cp * sy, cr * cp * sy - sr * sp * cy)


def read_chain(urdf):
    """The joints from ROOT to TIP, root first: (name, type, xyz, rpy, axis, lower, upper)."""
    robot = ET.parse(urdf).getroot()
    by_child = {}
    for j in robot.findall("joint"):
        origin = j.find("origin")
        xyz = [float(v) for v in (origin.get("xyz", "0 0 0") if origin is not None else "0 0 0").split()]
        rpy = [float(v) for v in (origin.get("rpy", "0 0 0") if origin is not None else "0 0 0").split()]
        axis_el = j.find("axis")
        axis = [float(v) for v in (axis_el.get("xyz") if axis_el is not None else "1 0 0").split()]
        limit = j.find("limit")
        lower = float(limit.get("lower", "0")) if limit is not None else 0.0
        upper = float(limit.get("upper", "0")) if limit is not None else 0.0
        by_child[j.find("child").get("link")] = (j.get("name"), j.get("type"), xyz, rpy, axis, lower, upper,
                                                 j.find("parent").get("link"))
    chain, link = [], TIP
    while link != ROOT:
        if link not in by_child:
            sys.exit(f"{urdf}: no joint leads to link '{link}' on the way from {ROOT} to {TIP}")
        j = by_child[link]
        chain.append((j[0], j[1], j[2], j[3], j[4], j[5], j[6], link))
        link = j[7]
    return chain[::-1]


def inertial(indent, link):
    mass, com, inertia = LINKS[link]
    return f'{indent}<inertial pos="{nums(com)}" mass="{num(mass)}" fullinertia="{nums(inertia)}"/>\n'


def capsule(indent, to):
    """A thin capsule from the body's origin to the next joint's origin (display only)."""
    if math.sqrt(sum(x * x for x in to)) < 1e-9:
        return ""
    return f'{indent}<geom type="capsule" fromto="0 0 0 {nums(to)}" size="0.04"/>\n'


def write_mjcf(urdf_path, urdf_shown):
    chain = read_chain(urdf_path)
    arm = [c[0] for c in chain if c[0] not in LOCKED and c[1] != "fixed"]
    if arm != list(JOINTS):
        sys.exit(f"{urdf_path}: the actuated joints {arm} are not the Fetch arm's {list(JOINTS)}")
    base_mass = LINKS["base_link"][0] + 2 * WHEEL_MASS + sum(LINKS[c[7]][0] for c in chain)
    wheel_force = WHEEL_EFFORT / WHEEL_RADIUS

    out = []
    w = out.append
    w("<!-- The Fetch for uampc's `mujoco` plant. Generated by scripts/fetch_mjcf.py from\n")
    w(f"     {urdf_shown} (chain {ROOT} -> {TIP}, {', '.join(f'{k} locked at {num(v)}' for k, v in LOCKED.items())});\n")
    w("     regenerate it rather than edit it. Masses, inertias, damping and effort limits are\n")
    w("     the Fetch's published numbers; the servo gains are explained in docs/physics.md. -->\n")
    w('<mujoco model="fetch">\n')
    w('  <compiler angle="radian" inertiafromgeom="false"/>\n')
    w(f'  <option timestep="0.002" integrator="Euler" gravity="0 0 {num(-GRAVITY)}"/>\n')
    w('  <default>\n')
    w('    <geom contype="0" conaffinity="0" rgba="0.6 0.6 0.65 1"/>\n')
    w('  </default>\n')
    w('  <worldbody>\n')
    w(f'    <body name="{ROOT}">\n')
    w('      <!-- The planar base: x, y in the world and the heading psi. -->\n')
    w('      <joint name="base_x" type="slide" axis="1 0 0"/>\n')
    w('      <joint name="base_y" type="slide" axis="0 1 0"/>\n')
    w('      <joint name="base_yaw" type="hinge" axis="0 0 1"/>\n')
    w(inertial("      ", ROOT))
    w('      <site name="base_drive"/>\n')
    w('      <geom type="cylinder" pos="0 0 0.18" size="0.28 0.18"/>\n')
    for wheel, pos in WHEELS.items():
        w(f'      <body name="{wheel}" pos="{nums(pos)}">\n')
        w(f'        <inertial pos="0 0 0" mass="{num(WHEEL_MASS)}" diaginertia="{nums(WHEEL_INERTIA)}"/>\n')
        w('      </body>\n')
    depth = 3
    for i, (name, jtype, xyz, rpy, axis, lower, upper, child) in enumerate(chain):
        ind = "  " * depth
        pos = [xyz[k] + LOCKED.get(name, 0.0) * axis[k] for k in range(3)]
        attrs = f'name="{child}" pos="{nums(pos)}"'
        if any(rpy):
            attrs += f' quat="{nums(rpy_quat(*rpy))}"'
        w(f"{ind}<body {attrs}>\n")
        inner = "  " * (depth + 1)
        if name in JOINTS:
            damping, effort = JOINTS[name]
            kind = {"revolute": "hinge", "continuous": "hinge", "prismatic": "slide"}[jtype]
            limits = f' limited="true" range="{num(lower)} {num(upper)}"' if jtype != "continuous" else ""
            w(f'{inner}<joint name="{name}" type="{kind}" axis="{nums(axis)}"{limits} damping="{num(damping)}"/>\n')
        w(inertial(inner, child))
        if i + 1 < len(chain):
            w(capsule(inner, chain[i + 1][2]))
        if child == TIP:
            w(f'{inner}<site name="end_effector"/>\n')
        depth += 1
    for d in range(depth - 1, 1, -1):
        w("  " * d + "</body>\n")
    w('  </worldbody>\n')
    w('  <actuator>\n')
    w('    <!-- Velocity servos: force = kv (ctrl - velocity), within forcerange. The base is\n')
    w('         driven along its heading and about its vertical axis, with the wheels\' summed\n')
    w('         limits, and held against sliding sideways up to friction. -->\n')

    def servo(name, target, limit):
        return (f'    <velocity name="{name}" {target} kv="{num(limit / SATURATION_ERROR)}"'
                f' forcelimited="true" forcerange="{nums((-limit, limit))}"/>\n')

    w(servo("base_forward", 'site="base_drive" gear="1 0 0 0 0 0"', 2 * wheel_force))
    w(servo("base_lateral", 'site="base_drive" gear="0 1 0 0 0 0"', LATERAL_FRICTION * base_mass * GRAVITY))
    w(servo("base_turn", 'joint="base_yaw"', wheel_force * TRACK_WIDTH))
    for name in arm:
        w(servo(name, f'joint="{name}"', JOINTS[name][1]))
    w('  </actuator>\n')
    w('</mujoco>\n')
    return "".join(out)


def main():
    here = Path(__file__).resolve().parent.parent
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--urdf", default=str(here / "data" / "fetch.urdf"))
    ap.add_argument("--out", default=str(here / "data" / "fetch_mujoco.xml"))
    ap.add_argument("--check", action="store_true", help="compare with --out instead of writing it")
    a = ap.parse_args()
    text = write_mjcf(a.urdf, "data/fetch.urdf")
    if a.check:
        old = Path(a.out).read_text() if Path(a.out).exists() else None
        if old != text:
            sys.exit(f"{a.out} differs from what scripts/fetch_mjcf.py writes: regenerate it")
        return
    Path(a.out).write_text(text)


if __name__ == "__main__":
    main()
