"""The closed-form catenaries of mooring lines: elastic, with a seabed and friction, in segments.

:func:`elastic_catenary` is the elastic catenary with seabed contact and friction (Jonkman,
*Dynamics modeling and loads analysis of an offshore floating wind turbine*, NREL 2007,
section 4.2; Irvine 1981), its two unknowns ``H`` and ``V_F`` found by a 2 x 2 root solve;
:func:`segmented_catenary` the same for a line of segments of their own line types, with
point bodies at the joints, and :func:`inextensible_profile` the inextensible catenary that
mooring codes start their statics from. They are independent of the finite elements: the
tests and the problems' ``exact()`` hold the Cosserat strings to them.
"""
from __future__ import annotations

import math

import attrs
import numpy as np
from ...framework.core.errors import ConvergenceError
from ...framework.core.roots import bracketed_root


def segmented_profile(segments, H, VA, LB, s, joints=()):
    """``x(s)``, ``z(s)`` at unstretched arc lengths ``s`` from the anchor of the segmented
    catenary with horizontal force ``H``, anchor vertical force ``VA`` and grounded length
    ``LB`` (:func:`segmented_catenary`; ``joints`` the net weights of points at the joints)."""
    s = np.asarray(s, dtype=float)
    x, z = np.zeros_like(s), np.zeros_like(s)
    for i, si in enumerate(s):
        xs = zs = s0 = 0.0
        V = VA
        for k, (length, EA, w) in enumerate(segments):
            a, b = s0, min(s0 + length, si)
            s0 += length
            if b <= a:
                break
            g = min(max(LB - a, 0.0), b - a)  # the grounded part of this piece
            xs += g * (1.0 + H / EA)
            a += g
            piece = b - a
            if piece > 0.0:
                V1 = V + w * piece
                xs += H / w * (math.asinh(V1 / H) - math.asinh(V / H)) + H * piece / EA
                zs += H / w * (math.sqrt(1 + (V1 / H) ** 2) - math.sqrt(1 + (V / H) ** 2)) \
                    + (V * piece + 0.5 * w * piece**2) / EA
                V = V1
            if b >= s0 and k < len(joints) and s0 > LB:  # past a suspended joint: its point's weight
                V += joints[k]
        x[i], z[i] = xs, zs
    return x, z


def segmented_catenary(XF, ZF, segments, CB=0.0, joints=()):
    """The elastic catenary of a line of segments ``(length, EA, w)``, anchor first, from the
    anchor (origin) to the fairlead ``(XF, ZF)``, without friction: ``(H, V_F, V_A, L_B)``, the
    horizontal force, the vertical forces at the fairlead and (up, on the line) at the anchor,
    and the grounded length. Each suspended piece is the closed-form elastic catenary of its
    segment (the vertical force grows by ``w`` per length along it); a line on the seabed
    (``CB = 0``) rests there from the anchor to the touchdown, stretched by ``H``, and leaves it
    with no vertical force. ``CB < 0``: the anchor is ``|CB|`` above the seabed, fully
    suspended (the line must not reach the seabed). ``joints[k]``: the net weight (weight less
    buoyancy; negative for a buoy) of a point body where segment ``k`` meets ``k + 1``; the
    vertical force jumps by it there (a grounded clump rests on the seabed; a grounded buoy, or
    a line a buoy lifts into a dip below the seabed, has no such equilibrium: an error). Solved
    for two unknowns by Newton (:func:`scipy.optimize.root`), independently of the finite
    elements."""
    L = sum(seg[0] for seg in segments)
    joints = tuple(float(P) for P in joints)
    if len(joints) > len(segments) - 1:
        raise ValueError(f"{len(joints)} joint loads for {len(segments) - 1} joints")
    W = sum(seg[0] * seg[2] for seg in segments) + sum(joints)
    tops = np.cumsum([seg[0] for seg in segments])  # each segment's top end (a joint, or the fairlead)

    def pieces(H, V0, start):
        """x and z over the line from arc ``start`` on, the vertical force being ``V0`` there."""
        x = z = 0.0
        s0, V = 0.0, V0
        for k, (length, EA, w) in enumerate(segments):
            a, b = max(s0, start), s0 + length
            s0 = b
            if b <= a:
                continue
            piece = b - a
            V1 = V + w * piece
            x += H / w * (math.asinh(V1 / H) - math.asinh(V / H)) + H * piece / EA
            z += H / w * (math.sqrt(1 + (V1 / H) ** 2) - math.sqrt(1 + (V / H) ** 2)) + (V * piece + 0.5 * w * piece**2) / EA
            V = V1 + (joints[k] if k < len(joints) else 0.0)
        return x, z, V

    def above_seabed(H, VA, LB):
        """Whether the line stays on or above the seabed (a buoy can lift it into a dip below)."""
        if min(joints, default=0.0) >= 0.0:
            return True  # the vertical force only grows along the line: no dip
        floor = min(CB, 0.0)
        _, pz = segmented_profile(segments, H, VA, LB, np.linspace(LB, L, 801), joints)
        return float(pz.min()) >= floor - 1e-9 * L

    def grounded(H, LB):
        x, s0 = 0.0, 0.0
        for length, EA, _ in segments:
            piece = min(max(LB - s0, 0.0), length)
            x += piece * (1.0 + H / EA)
            s0 += length
        return x

    import scipy.optimize  # here, not at import: a dynamic run's start needs only bracketed_root

    def solve(residual, p0):
        sol = scipy.optimize.root(lambda p: np.array(residual(math.exp(p[0]), p[1])) / L, [math.log(p0[0]), p0[1]],
                                  method="hybr", tol=1e-14)
        H, q = math.exp(sol.x[0]), float(sol.x[1])
        ok = bool(np.all(np.isfinite(sol.x))) and max(abs(v) for v in residual(H, q)) < 1e-9 * L
        return ok, H, q

    start = (0.1 * abs(W) + 1e-12, 0.0, 0.0)
    if W > 0.0:
        try:  # a start: the uniform line of the same weight
            one = elastic_catenary(XF, ZF, L, min(seg[1] for seg in segments), W / L, 0.0)
            start = (one.H, one.VA, one.LB)
        except ConvergenceError:
            pass

    def suspended(H, VA):
        x, z, _ = pieces(H, VA, 0.0)
        return x - XF, z - ZF

    ok, H, VA = solve(suspended, (start[0], start[1] if start[2] == 0.0 else 0.0))
    if ok and (CB < 0 or VA >= 0.0) and above_seabed(H, VA, 0.0):
        return H, VA + W, VA, 0.0
    if CB < 0:
        raise ConvergenceError("no suspended segmented catenary for these ends")

    def touching(H, LB):
        x, z, _ = pieces(H, 0.0, LB)
        return grounded(H, LB) + x - XF, z - ZF

    def valid(H, V0, LB):
        return not any(P < 0.0 and top <= LB for P, top in zip(joints, tops)) and above_seabed(H, V0, LB)

    # The vertical force jumps at a loaded joint, where the residual in LB jumps too: Newton
    # starts once between every two such joints and, for a clump, the touchdown is also sought
    # at the joint itself (the line leaving the seabed at the clump, with a vertical force V0
    # in [0, P] just past it).
    marks = sorted({0.0, L, *(top for P, top in zip(joints, tops) if P != 0.0)})
    starts = [(start[0], start[2])]
    if len(marks) > 2:
        starts += [(start[0], 0.5 * (lo + hi)) for lo, hi in zip(marks[:-1], marks[1:])]
    if any(joints):
        try:  # the same line without its points: right where they all lie on the seabed
            H0, _, _, LB0 = segmented_catenary(XF, ZF, segments, CB)
            starts.insert(0, (H0, LB0))
        except ConvergenceError:
            pass
    for p0 in starts:
        ok, H, LB = solve(touching, p0)
        if ok and 0.0 <= LB <= L and valid(H, 0.0, LB):
            return H, pieces(H, 0.0, LB)[2], 0.0, LB
    for P, top in zip(joints, tops):
        if P <= 0.0:
            continue

        def pinned(H, V0, top=top):
            x, z, _ = pieces(H, V0, top)
            return grounded(H, top) + x - XF, z - ZF

        ok, H, V0 = solve(pinned, (start[0], 0.5 * P))
        if ok and 0.0 <= V0 <= P and valid(H, V0, top):
            return H, pieces(H, V0, top)[2], 0.0, top
    raise ConvergenceError("the segmented catenary with seabed contact did not solve")


def inextensible_profile(XF, ZF, L, floor, samples=16001):
    """Points ``(x, z)`` along the inextensible catenary of length ``L`` from the origin to
    ``(XF, ZF)`` over a flat seabed at height ``floor <= 0``: lying on it from the anchor to a
    touchdown where the line is long enough (anchor on the seabed), else hanging free (a
    straight line where it is too short to sag). The start of :meth:`MooringLine.guess`."""
    t = np.linspace(0.0, 1.0, samples)
    reach = math.hypot(XF, ZF)
    if L <= reach * (1.0 + 1e-12):
        return XF * t, ZF * t
    if floor == 0.0 and ZF > 0.0 and L - ZF < XF:  # touchdown: a = (Ls^2 - ZF^2) / (2 ZF), x_s = a asinh(Ls / a)
        def gap(Ls):
            a = (Ls * Ls - ZF * ZF) / (2.0 * ZF)
            return (L - Ls) + a * math.asinh(Ls / a) - XF
        lo, hi = ZF * (1.0 + 1e-12), L
        if gap(lo) > 0.0 > gap(hi) or gap(lo) < 0.0 < gap(hi):
            Ls = bracketed_root(gap, lo, hi, xtol=1e-12 * L)
            a = (Ls * Ls - ZF * ZF) / (2.0 * ZF)
            x_td = L - Ls
            xs = XF * t
            zs = np.where(xs <= x_td, 0.0, a * (np.cosh((xs - x_td) / a) - 1.0))
            return xs, zs
    # free hanging: L^2 - ZF^2 = (2 a sinh(XF / (2 a)))^2, then the vertex from the end heights
    k = math.sqrt(L * L - ZF * ZF)
    a = bracketed_root(lambda a: 2.0 * a * math.sinh(XF / (2.0 * a)) - k, XF / 1400.0, 1e6 * (L + XF))
    xv = 0.5 * XF - a * math.atanh(ZF / L)  # ZF / L = tanh((XF - 2 xv) / (2 a))
    xs = XF * t
    zs = a * (np.cosh((xs - xv) / a) - math.cosh(xv / a))
    return xs, np.maximum(zs, floor)


def equal_chords(xs, zs, n, sweeps=8):
    """``n + 1`` points on the polyline ``(xs, zs)`` from its first to its last point with equal
    chords between neighbours; returns their x, z and the sum of the chords. The arc between
    neighbours is rescaled by its arc-to-chord ratio a few times (each sweep is one
    vectorised pass), which equalises the chords where the curve bends."""
    arc = np.concatenate([[0.0], np.cumsum(np.hypot(np.diff(xs), np.diff(zs)))])
    s = np.linspace(0.0, arc[-1], n + 1)
    for _ in range(sweeps):
        px, pz = np.interp(s, arc, xs), np.interp(s, arc, zs)
        chord = np.maximum(np.hypot(np.diff(px), np.diff(pz)), 1e-300)
        steps = np.diff(s) / chord  # arc per unit chord on each segment
        s = np.concatenate([[0.0], np.cumsum(steps / steps.sum() * arc[-1])])
        s[-1] = arc[-1]
    px, pz = np.interp(s, arc, xs), np.interp(s, arc, zs)
    return px, pz, float(np.hypot(np.diff(px), np.diff(pz)).sum())


@attrs.frozen
class CatenarySolution:
    """The elastic catenary with the seabed: fairlead forces ``H`` (horizontal) and ``VF``
    (vertical, up), anchor forces ``HA``, ``VA``, grounded length ``LB``."""

    H: float
    VF: float
    HA: float
    VA: float
    LB: float
    EA: float
    w: float
    CB: float
    L: float

    def tension(self, s):
        s = np.asarray(s, dtype=float)
        if self.LB > 0.0:
            ground = np.maximum(self.H + self.CB * self.w * (s - self.LB), 0.0) if self.CB > 0 else np.full_like(s, self.H)
            hang = np.hypot(self.H, self.w * (s - self.LB))
            return np.where(s <= self.LB, ground, hang)
        return np.hypot(self.H, self.VA + self.w * s)

    def profile(self, s):
        """``x(s)``, ``z(s)`` (from the anchor) and the tension along the unstretched arc length."""
        s = np.asarray(s, dtype=float)
        H, w, EA, LB = self.H, self.w, self.EA, self.LB
        T = self.tension(s)
        if LB > 0.0:
            sg = np.minimum(s, LB)
            if self.CB > 0:  # the stretch of the grounded part: the integral of T / EA
                s0 = max(LB - H / (self.CB * w), 0.0)
                u = np.maximum(sg - s0, 0.0)
                Ta = max(H - self.CB * w * LB, 0.0)
                stretch = (Ta * u + 0.5 * self.CB * w * u * u) / EA
            else:
                stretch = H * sg / EA
            xg = sg + stretch
            r = np.maximum(s - LB, 0.0)
            x = xg + H / w * np.arcsinh(w * r / H) + H * r / EA
            z = H / w * (np.sqrt(1.0 + (w * r / H) ** 2) - 1.0) + w * r * r / (2.0 * EA)
            return x, z, T
        VA = self.VA
        x = H / w * (np.arcsinh((VA + w * s) / H) - np.arcsinh(VA / H)) + H * s / EA
        z = H / w * (np.sqrt(1.0 + ((VA + w * s) / H) ** 2) - np.sqrt(1.0 + (VA / H) ** 2)) \
            + (VA * s + 0.5 * w * s * s) / EA
        return x, z, T


def elastic_catenary(XF, ZF, L, EA, w, CB=0.0) -> CatenarySolution:
    """Solve the elastic catenary from the anchor (origin) to the fairlead ``(XF, ZF)``: fully
    suspended, or (anchor on the seabed, ``CB >= 0``) resting on it from the anchor to the
    touchdown with friction ``CB w`` per length. ``CB < 0``: the anchor is ``|CB|`` above the
    seabed and the line must not reach it (else ``ConvergenceError``)."""
    floor = -max(0.0, -CB)
    mu = max(0.0, CB)

    def suspended(H, VF):
        VA = VF - w * L
        fx = H / w * (math.asinh(VF / H) - math.asinh(VA / H)) + H * L / EA - XF
        fz = H / w * (math.sqrt(1 + (VF / H) ** 2) - math.sqrt(1 + (VA / H) ** 2)) + (VF * L - 0.5 * w * L * L) / EA - ZF
        return fx, fz

    def touching(H, VF):
        LB = L - VF / w
        extra = (LB - H / (mu * w)) if mu > 0 else 0.0
        fric = mu * w / (2 * EA) * (-LB * LB + extra * max(extra, 0.0)) if mu > 0 else 0.0
        fx = LB + H / w * math.asinh(VF / H) + H * L / EA + fric - XF
        fz = H / w * (math.sqrt(1 + (VF / H) ** 2) - 1) + VF * VF / (2 * EA * w) - ZF
        return fx, fz

    # Jonkman's start: lambda from the inextensible geometry
    reach = math.hypot(XF, ZF)
    lam = math.sqrt(3.0 * ((L * L - ZF * ZF) / (XF * XF) - 1.0)) if L > reach and XF > 0 else 0.2
    lam = max(lam, 1e-3)
    H0 = max(abs(w * XF / (2.0 * lam)), 1e-6 * w * L)
    V0 = 0.5 * w * (ZF / math.tanh(lam) + L)

    import scipy.optimize  # here, not at import: a dynamic run's start needs only bracketed_root

    def solve(eqs, H0, V0):
        def f(p):
            H, VF = math.exp(p[0]), p[1]
            return np.array(eqs(H, VF)) / max(L, 1.0)
        sol = scipy.optimize.root(f, [math.log(H0), V0], method="hybr", tol=1e-14)
        H, VF = math.exp(sol.x[0]), float(sol.x[1])
        ok = bool(np.all(np.isfinite(sol.x))) and max(abs(v) for v in eqs(H, VF)) < 1e-9 * max(L, 1.0)
        return ok, H, VF

    ok, H, VF = solve(suspended, H0, V0)
    if not ok and reach >= L * (1.0 - 1e-3):  # a taut line: start from the tension of its stretch
        T = EA * max(reach / L - 1.0, 0.0) + 0.5 * w * L
        ok, H, VF = solve(suspended, max(T * XF / reach, 1e-6 * w * L), T * ZF / reach + 0.5 * w * L)
    if ok and VF - w * L >= 0.0 or (ok and CB < 0):
        sol = CatenarySolution(H, VF, H, VF - w * L, 0.0, EA, w, mu, L)
        if CB < 0:
            s = np.linspace(0.0, L, 2001)
            if sol.profile(s)[1].min() < floor - 1e-9 * L:
                raise ConvergenceError("the suspended line reaches the seabed below a raised anchor: not covered "
                                       "by this closed form")
        return sol
    if CB < 0:
        raise ConvergenceError("no suspended elastic catenary for these ends")
    ok, H, VF = solve(touching, H0, min(max(V0, 1e-3 * w * L), 0.999 * w * L))
    if not ok or not 0.0 <= VF <= w * L:
        raise ConvergenceError("the elastic catenary with seabed contact did not solve")
    LB = L - VF / w
    return CatenarySolution(H, VF, max(H - mu * w * LB, 0.0), 0.0, LB, EA, w, mu, L)


def sloped_catenary(XF, ZF, L, EA, w, slope) -> dict:
    """The elastic catenary from an anchor (origin) on a plane seabed rising at ``slope`` degrees
    towards the fairlead ``(XF, ZF)``, without friction: ``{"fAH", "fAV", "fBH", "fBV", "LBot"}``
    in MoorPy's signs (the line's forces on its ends).

    The grounded part lies straight along the plane from the anchor, its tension growing by
    ``w sin(slope)`` per length up the slope (from zero, where the slope is steep enough that
    the line lies slack from the anchor); it leaves the plane tangentially at the
    touchdown, where the suspended catenary starts with a vertical force ``H tan(slope)``.
    Two unknowns, ``H`` and the grounded length ``L_B``, close the two ends; a line that does
    not reach the plane is the suspended elastic catenary."""
    a = math.radians(slope)
    c, s, t = math.cos(a), math.sin(a), math.tan(a)

    def ends(H, LB):
        T_td = H / c
        if s <= 0.0 or T_td >= w * s * LB:  # taut to the anchor
            grounded = LB + (T_td * LB - 0.5 * w * s * LB * LB) / EA  # stretched length along the plane
        else:  # slack from the anchor up to where the weight along the plane has taken the tension
            grounded = LB + T_td * T_td / (2.0 * w * s * EA)
        Ls = L - LB
        V0 = H * t
        VF = V0 + w * Ls
        xs = H / w * (math.asinh(VF / H) - math.asinh(V0 / H)) + H * Ls / EA
        zs = H / w * (math.sqrt(1 + (VF / H) ** 2) - math.sqrt(1 + (V0 / H) ** 2)) + (V0 * Ls + 0.5 * w * Ls * Ls) / EA
        return grounded * c + xs - XF, grounded * s + zs - ZF

    import scipy.optimize  # here, not at import: a dynamic run's start needs only bracketed_root

    flat = elastic_catenary(XF, ZF, L, EA, w, 0.0)

    def f(p):
        return np.array(ends(math.exp(p[0]), p[1])) / max(L, 1.0)

    sol = scipy.optimize.root(f, [math.log(flat.H), max(flat.LB, 0.1 * L)], method="hybr", tol=1e-14)
    H, LB = math.exp(sol.x[0]), float(sol.x[1])
    if not (sol.success or max(abs(v) for v in ends(H, LB)) < 1e-9 * L) or not 0.0 < LB < L:
        suspended = elastic_catenary(XF, ZF, L, EA, w, -1e-12 * L)  # clear of the plane: as if none
        return {"fAH": suspended.HA, "fAV": suspended.VA, "fBH": -suspended.H, "fBV": -suspended.VF, "LBot": 0.0}
    T_anchor = max(H / c - w * s * LB, 0.0)
    return {"fAH": T_anchor * c, "fAV": T_anchor * s, "fBH": -H, "fBV": -(H * t + w * (L - LB)), "LBot": LB}


def sloped_profile(XF, ZF, L, w, slope, samples=4001):
    """A dense polyline ``(x, z)`` of the inextensible line of :func:`sloped_catenary` (its shape
    for a stiff line): straight along the plane to the touchdown, the catenary after it."""
    sol = sloped_catenary(XF, ZF, L, 1e6 * w * L, w, slope)
    a = math.radians(slope)
    H, LB = -sol["fBH"], sol["LBot"]
    V0 = H * math.tan(a) if LB > 0.0 else sol["fAV"]
    s = np.linspace(0.0, L, samples)
    sigma = np.maximum(s - LB, 0.0)
    on = np.minimum(s, LB)
    x = on * math.cos(a) + H / w * (np.arcsinh((V0 + w * sigma) / H) - math.asinh(V0 / H))
    z = on * math.sin(a) + H / w * (np.sqrt(1.0 + ((V0 + w * sigma) / H) ** 2) - math.sqrt(1.0 + (V0 / H) ** 2))
    return x, z
