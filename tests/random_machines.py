"""Random machines of the class (tests only): three prismatic axes and two revolute ones split
between the tool and work chains, with random, non-orthogonal or measured (float) directions;
an independent product-of-exponentials FK and a multistart numerical IK (scipy) to judge the
engine's answers. Nothing here imports the derivation or the runtime.
"""

from __future__ import annotations

import math

import numpy as np
import yaml

SPLITS = ("tool-tool", "work-work", "tool-work")


def unit(v):
    v = np.asarray(v, float)
    return v / np.linalg.norm(v)


def rodrigues(w, t):
    w = unit(w)
    K = np.array([[0, -w[2], w[1]], [w[2], 0, -w[0]], [-w[1], w[0], 0]])
    return np.eye(3) + math.sin(t) * K + (1 - math.cos(t)) * K @ K


def tilt(v, angle, rng):
    """v turned by ``angle`` rad about a random axis normal to it."""
    v = unit(v)
    n = unit(np.cross(v, rng.normal(size=3)))
    return rodrigues(n, angle) @ v


def description(name, split, rev_axes, rng, *, prismatic=None, tool_axis=(0, 0, 1)):
    """A machine description (dict): X, Y, Z in the tool chain; revolute joints R1, R2 by split."""
    prismatic = prismatic if prismatic is not None else np.eye(3)
    pts = {"R1_p": rng.uniform(-80, 80, 3).round(3), "R2_p": rng.uniform(-80, 80, 3).round(3),
           "T_tip": rng.uniform(-50, 50, 3).round(3), "O_w": rng.uniform(-60, 60, 3).round(3)}
    joints = {ax: {"type": "prismatic", "axis": [float(x) for x in prismatic[i]], "limits": [-1e5, 1e5]}
              for i, ax in enumerate("XYZ")}
    for j, w in zip(("R1", "R2"), rev_axes):
        joints[j] = {"type": "revolute", "axis": [float(x) for x in w], "point": f"{j}_p",
                     "limits": [-360, 360]}
    tool, work = ["X", "Y", "Z"], []
    if split == "tool-tool":
        tool += ["R1", "R2"]
    elif split == "work-work":
        work += ["R1", "R2"]
    else:
        tool += ["R1"]
        work += ["R2"]
    return {"name": name, "points": {k: [float(x) for x in v] for k, v in pts.items()},
            "joints": joints, "tool_chain": tool, "work_chain": work,
            "tool": {"point": "T_tip", "axis": [float(x) for x in tool_axis]}, "work": {"origin": "O_w"}}


def write(desc, path):
    path.write_text(yaml.safe_dump(desc, sort_keys=False))
    return path


class PoE:
    """The description's forward kinematics, written here from the description alone."""

    def __init__(self, desc):
        self.d = desc
        self.pts = {k: np.asarray(v, float) for k, v in desc["points"].items()}
        # per revolute joint (K, K @ K) of its unit axis: the rotations alone, for direction()
        self._kk = {}
        for j, jt in desc["joints"].items():
            if jt["type"] == "revolute":
                w = unit(jt["axis"])
                K = np.array([[0, -w[2], w[1]], [w[2], 0, -w[0]], [-w[1], w[0], 0]])
                self._kk[j] = (K, K @ K)

    def _g(self, chain, q):
        R, p = np.eye(3), np.zeros(3)
        for j in chain:
            jt = self.d["joints"][j]
            w = np.asarray(jt["axis"], float)
            if jt["type"] == "prismatic":
                Rj, pj = np.eye(3), w * q[j]
            else:
                c = self.pts[jt["point"]]
                Rj = rodrigues(w, q[j])
                pj = c - Rj @ c
            R, p = R @ Rj, R @ pj + p
        return R, p

    def _rot(self, chain, q):
        R = np.eye(3)
        for j in chain:
            if j in self._kk:
                K, K2 = self._kk[j]
                R = R @ (np.eye(3) + math.sin(q[j]) * K + (1 - math.cos(q[j])) * K2)
        return R

    def direction(self, q):
        """The tool axis in the work frame (unit): target()'s O from the rotations alone (the
        prismatic joints move no direction), for the multistart's residual."""
        return self._rot(self.d["work_chain"], q).T @ (self._rot(self.d["tool_chain"], q)
                                                       @ np.asarray(self.d["tool"]["axis"], float))

    def target(self, q):
        """(P, O): the tool point and axis in the work frame (mm, unit)."""
        Rt, pt = self._g(self.d["tool_chain"], q)
        Rw, pw = self._g(self.d["work_chain"], q)
        tip = Rt @ self.pts[self.d["tool"]["point"]] + pt
        u = Rt @ np.asarray(self.d["tool"]["axis"], float)
        o = self.pts[self.d["work"]["origin"]]
        # work frame: g_W * (I, o)
        return Rw.T @ (tip - pw) - o, Rw.T @ u


#: the multistart's evaluations per start. Why 60: a start that reaches a solution took at most
#: 35 (measured over the normal suite's random machines, near-singular targets included: Gauss-
#: Newton on a zero residual); one that does not crept on to scipy's default 200 (a nonzero local
#: minimum at tolerances of 1e-15), which was 90 % of the suite's oracle time
ORACLE_MAX_NFEV = 60


def direction_solutions(desc, O, starts=40, seed=0):
    """Distinct (R1, R2) (mod 2 pi) turning the tool axis onto O: scipy least_squares from
    many starts (the position then follows linearly, one solution per direction solution)."""
    from scipy.optimize import least_squares

    fk = PoE(desc)
    rng = np.random.default_rng(seed)

    def res(t):
        return fk.direction({"R1": t[0], "R2": t[1]}) - O

    found = []
    for _ in range(starts):
        r = least_squares(res, rng.uniform(-math.pi, math.pi, 2), xtol=1e-15, ftol=1e-15, gtol=1e-15,
                          max_nfev=ORACLE_MAX_NFEV)
        if np.linalg.norm(r.fun) > 1e-10:
            continue
        t = np.mod(r.x + math.pi, 2 * math.pi) - math.pi
        if not any(np.allclose(angle_diff(t, f), 0, atol=1e-5) for f in found):
            found.append(t)
    return found


def angle_diff(a, b):
    return np.mod(np.asarray(a) - np.asarray(b) + math.pi, 2 * math.pi) - math.pi


def cli_batch_rows(main, path, P, O, tmp_path) -> tuple[int, list[dict]]:
    """`drillrivet ik --machine PATH --batch in.csv --out out.csv` on targets (P, O): (exit
    code, the output rows as dicts of strings)."""
    import csv

    src, dst = tmp_path / "in.csv", tmp_path / "out.csv"
    with open(src, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["x", "y", "z", "dx", "dy", "dz"])
        w.writerows([[repr(float(x)) for x in (*P[k], *O[k])] for k in range(len(P))])
    rc = main(["ik", "--machine", str(path), "--batch", str(src), "--out", str(dst)])
    if rc != 0:
        return rc, []
    with open(dst) as fh:
        return rc, list(csv.DictReader(fh))
