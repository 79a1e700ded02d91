"""The closed forms' twist parts as one compiled loop over the poses (numba; the optional extra ``spr3pin[fast]``).

The same equations as the numpy reference, :func:`spr3pin.paper.closedform.deflect` (Eqs. 2-34) and
:func:`spr3pin.paper.completed.deflect` (the three named terms), pose by pose in scalars: no (N, 6, 6)
temporaries, one pass over the poses, the output written in place. Per pose: the inverse kinematics (Eqs. 2-8),
the generalized Jacobian J (Eq. 12) and J^-1 by LU with partial pivoting, the joint-space compliances of
the four groups per limb (Eqs. 26-32, the S joint's in {R4} by Eqs. 29-31), the gravity wrenches (Eq. 12),
rho'' (Eqs. 33-34) and then $t = J^-1 (Cbar (J^-T $w)) + J^-1 rho'' (Eqs. 20-22), Cbar applied as its 2 x 2
block per limb. It is imported only through :mod:`spr3pin.paper.fast`, which packs the parameters, checks the
inputs and hands every pose this kernel flags (unreachable, singular, near-singular, a limb shorter than L0,
a limb-body split that is not a beam) to the reference, so that errors and their messages are the
reference's. tests/paper/test_fast.py checks it against the reference to 1e-12.
"""

from __future__ import annotations

import math

import numpy as np

try:  # the optional extra spr3pin[fast]; spr3pin.paper.fast imports this module only if numba is there
    from numba import njit
except ImportError as exc:
    raise ImportError("spr3pin.paper.kernel needs numba: pip install 'spr3pin[fast]'") from exc

#: Per-pose flags (0: computed here).
OK, UNREACHABLE, SINGULAR, CONDITION, SHORT, SPLIT = 0, 1, 2, 3, 4, 5

# Indices into the packed parameter vector (spr3pin.paper.fast.pack).
D, E, B1, M_P, M_L, G, L_L, T, RG0 = 0, 1, 2, 3, 4, 5, 6, 7, 8  # RG0: 8, 9, 10
L0, EA, C_NUT, C_BEARING, C_MOTOR_LEAD, C_YY_PJ = 11, 12, 13, 14, 15, 16
C_ZZ_LB, CYY_MIN, CYY_MAX, CYZ_MIN, CYZ_MAX, C_YY_R, C_ZZ_R, C_XA_R, Q_MIN, Q_MAX = 17, 18, 19, 20, 21, 22, 23, 24, 25, 26
N_PARAMS = 27
# Integer codes.
# SYMMETRIC: every C_j exactly symmetric; TOTAL: write the total twist alone, out (N, 1, 6)
FRAMES_R4, Q_RULE, SELF_WEIGHT, COMPLETED, SYMMETRIC, TOTAL = 0, 1, 2, 3, 4, 5
RULE_LINEAR, RULE_MIN, RULE_MAX = 0, 1, 2
WEIGHT_UNIFORM, WEIGHT_POINT, WEIGHT_NONE = 0, 1, 2
MAX_CONDITION = 1e6  # spr3pin.spr3.kinematics.MAX_JACOBIAN_CONDITION (passed in by the caller's check)


@njit(cache=True, inline="always", error_model="numpy", fastmath={"contract"})
def _cross(a0: float, a1: float, a2: float, b0: float, b1: float, b2: float) -> tuple[float, float, float]:
    return a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0


@njit(cache=True, inline="always", error_model="numpy", fastmath={"contract"})
def _sag(model: int, q: float, load: float, c_yy: float, l_L: float) -> float:
    """spr3pin.paper.closedform.limb_self_weight_sag for one limb."""
    if model == WEIGHT_NONE:
        return 0.0
    EI = q**3 / (3.0 * c_yy)
    if model == WEIGHT_POINT:
        a = l_L
        f = q**2 * (3 * a - q) if q <= a else a**2 * (3 * q - a)
        return load * f / (6 * EI)
    L = 2.0 * l_L
    f = q**2 * (6 * L**2 - 4 * L * q + q**2) if q <= L else L**3 * (4 * q - L)
    return load / L * f / (24 * EI)


@njit(cache=True, error_model="numpy", fastmath={"contract"})
def _invert(J: np.ndarray, A: np.ndarray, Jinv: np.ndarray, perm: np.ndarray) -> bool:
    """J^-1 into Jinv by LU with partial pivoting (A: work space); False if a pivot is zero."""
    n = 6
    for i in range(n):
        perm[i] = i
        for j in range(n):
            A[i, j] = J[i, j]
    for k in range(n):
        p = k
        big = abs(A[k, k])
        for i in range(k + 1, n):
            if abs(A[i, k]) > big:
                big = abs(A[i, k])
                p = i
        if big == 0.0:
            return False
        if p != k:
            for j in range(n):
                A[k, j], A[p, j] = A[p, j], A[k, j]
            perm[k], perm[p] = perm[p], perm[k]
        inv = 1.0 / A[k, k]
        for i in range(k + 1, n):
            A[i, k] *= inv
            f = A[i, k]
            if f != 0.0:
                for j in range(k + 1, n):
                    A[i, j] -= f * A[k, j]
    for c in range(n):  # solve A x = P e_c
        for i in range(n):
            s = 1.0 if perm[i] == c else 0.0
            for j in range(i):
                s -= A[i, j] * Jinv[j, c]
            Jinv[i, c] = s
        for i in range(n - 1, -1, -1):
            s = Jinv[i, c]
            for j in range(i + 1, n):
                s -= A[i, j] * Jinv[j, c]
            Jinv[i, c] = s / A[i, i]
    return True


@njit(cache=True, error_model="numpy", fastmath={"contract"})
def parts(poses: np.ndarray, wrench: np.ndarray, pv: np.ndarray, Cj: np.ndarray, bpts: np.ndarray, a0: np.ndarray,
          s1: np.ndarray, codes: np.ndarray, sign: float, out: np.ndarray, flags: np.ndarray) -> None:
    """Twist parts of every pose into ``out`` (N, 4 or 7, 6): PARTS (and TERMS with ``codes[COMPLETED]``), or with
    ``codes[TOTAL]`` their sum into ``out`` (N, 1, 6);
    ``flags`` (N,) per pose (module constants). ``wrench``: (1, 6) for all poses or (N, 6)."""
    n = poses.shape[0]
    per_pose = wrench.shape[0] == n and n > 1
    d, e, b1 = pv[D], pv[E], pv[B1]
    mP, mL, g, lL, t = pv[M_P], pv[M_L], pv[G], pv[L_L], pv[T]
    frames_r4 = codes[FRAMES_R4] == 1
    rule, weight, completed = codes[Q_RULE], codes[SELF_WEIGHT], codes[COMPLETED] == 1
    symmetric = codes[SYMMETRIC] == 1
    total = codes[TOTAL] == 1
    J = np.empty((6, 6))
    A = np.empty((6, 6))
    Ji = np.empty((6, 6))
    perm = np.empty(6, np.int64)
    c = np.empty((3, 3))
    s4 = np.empty((3, 3))
    s5 = np.empty((3, 3))
    nn = np.empty((3, 3))
    q = np.empty(3)
    caa = np.empty(3)
    ccc = np.empty(3)
    cac = np.empty(3)
    cyy = np.empty(3)
    cyz = np.empty(3)
    czx = np.empty(3)
    cyx = np.empty(3)
    cols = np.empty((3, 3, 3))  # frame j, column, xyz
    proj = np.empty((3, 3))  # axis a of {R4}, column
    W = np.empty((3, 6))  # wrenches: external, platform, limbs
    rho = np.empty(6)
    rhs = np.empty((4, 6))  # joint-space vectors: the three Cbar J^-T w and rho''
    terms = np.empty((3, 6))
    sag_lb = np.empty(3)
    for k in range(n):
        flags[k] = OK
        x, y, z = poses[k, 0], poses[k, 1], poses[k, 2]
        # inverse kinematics, Eqs. (2)-(8)
        disc = y * y + z * z - d * d
        S = math.sqrt(max(disc, 0.0))
        if not (disc > 0.0 and z > 0.0):
            flags[k] = UNREACHABLE
            continue
        tau = -(y + d) / (z + S)  # tan(alpha / 2), Eq. (7) in the stable form: cos and sin without trigonometry
        ca, sa = (1.0 - tau * tau) / (1.0 + tau * tau), 2.0 * tau / (1.0 + tau * tau)
        den = z * ca - (y + b1) * sa
        if not den > 0.0:
            flags[k] = UNREACHABLE
            continue
        hyp = math.sqrt(x * x + den * den)  # beta = atan2(x, den), den > 0
        cb, sb = den / hyp, x / hyp
        # R = [u v w] (Eq. 2)
        u0, u1, u2 = cb, sa * sb, -ca * sb
        v0, v1, v2 = 0.0, ca, sa
        w0, w1, w2 = sb, -sa * cb, ca * cb
        bad = False
        for i in range(3):
            ax, ay = a0[i, 0], a0[i, 1]  # a0_z = 0
            c[i, 0] = (u0 * ax + v0 * ay) + d * v0 - e * w0
            c[i, 1] = (u1 * ax + v1 * ay) + d * v1 - e * w1
            c[i, 2] = (u2 * ax + v2 * ay) + d * v2 - e * w2
            r0 = x - bpts[i, 0] + c[i, 0]
            r1 = y - bpts[i, 1] + c[i, 1]
            r2 = z - bpts[i, 2] + c[i, 2]
            qi = math.sqrt(r0 * r0 + r1 * r1 + r2 * r2)
            q[i] = qi
            s4[i, 0], s4[i, 1], s4[i, 2] = r0 / qi, r1 / qi, r2 / qi
            if i == 0:
                s5[i, 0], s5[i, 1], s5[i, 2] = u0, u1, u2
            elif i == 1:
                s5[i, 0], s5[i, 1], s5[i, 2] = v0, v1, v2
            else:
                s5[i, 0], s5[i, 1], s5[i, 2] = -v0, -v1, -v2
            nn[i, 0], nn[i, 1], nn[i, 2] = _cross(s5[i, 0], s5[i, 1], s5[i, 2], s4[i, 0], s4[i, 1], s4[i, 2])
            t0, t1, t2 = _cross(s4[i, 0], s4[i, 1], s4[i, 2], s1[i, 0], s1[i, 1], s1[i, 2])
            s2n = math.sqrt(t0 * t0 + t1 * t1 + t2 * t2)
            if not s2n > 1e-6:
                bad = True
            # entries of sum_j R_4j C_j R_4j^T in {R4} (Eqs. 29-31): (z4 z4), (y4 y4), (y4 z4), (z4 x4), (y4 x4);
            # a frame that is {R4} itself adds its C_j's entries (R_4j = I)
            e22 = e11 = e12 = e20 = e10 = 0.0
            n_frames = 3
            if frames_r4:
                n_frames = 0
            else:
                y0, y1, y2 = t0 / s2n, t1 / s2n, t2 / s2n  # s2
                z0, z1, z2 = _cross(s1[i, 0], s1[i, 1], s1[i, 2], y0, y1, y2)
                cols[0, 0, 0], cols[0, 0, 1], cols[0, 0, 2] = s1[i, 0], s1[i, 1], s1[i, 2]
                cols[0, 1, 0], cols[0, 1, 1], cols[0, 1, 2] = y0, y1, y2
                cols[0, 2, 0], cols[0, 2, 1], cols[0, 2, 2] = z0, z1, z2
                x0, x1, x2 = _cross(y0, y1, y2, s4[i, 0], s4[i, 1], s4[i, 2])
                cols[1, 0, 0], cols[1, 0, 1], cols[1, 0, 2] = x0, x1, x2
                cols[1, 1, 0], cols[1, 1, 1], cols[1, 1, 2] = y0, y1, y2
                cols[1, 2, 0], cols[1, 2, 1], cols[1, 2, 2] = s4[i, 0], s4[i, 1], s4[i, 2]
                n_frames = 2
            for j in range(n_frames):
                for col in range(3):
                    proj[1, col] = cols[j, col, 0] * s5[i, 0] + cols[j, col, 1] * s5[i, 1] + cols[j, col, 2] * s5[i, 2]
                    proj[2, col] = cols[j, col, 0] * s4[i, 0] + cols[j, col, 1] * s4[i, 1] + cols[j, col, 2] * s4[i, 2]
                    if completed:
                        proj[0, col] = cols[j, col, 0] * nn[i, 0] + cols[j, col, 1] * nn[i, 1] + cols[j, col, 2] * nn[i, 2]
                for row in range(3):
                    ap1 = Cj[j, row, 0] * proj[1, 0] + Cj[j, row, 1] * proj[1, 1] + Cj[j, row, 2] * proj[1, 2]
                    ap2 = Cj[j, row, 0] * proj[2, 0] + Cj[j, row, 1] * proj[2, 1] + Cj[j, row, 2] * proj[2, 2]
                    e22 += proj[2, row] * ap2
                    e11 += proj[1, row] * ap1
                    e12 += proj[1, row] * ap2
                    if completed:
                        if symmetric:  # p2' C p0 = p0' C p2, p1' C p0 = p0' C p1
                            e20 += proj[0, row] * ap2
                            e10 += proj[0, row] * ap1
                        else:
                            ap0 = Cj[j, row, 0] * proj[0, 0] + Cj[j, row, 1] * proj[0, 1] + Cj[j, row, 2] * proj[0, 2]
                            e20 += proj[2, row] * ap0
                            e10 += proj[1, row] * ap0
            for j in range(n_frames, 3):
                e22 += Cj[j, 2, 2]
                e11 += Cj[j, 1, 1]
                e12 += Cj[j, 1, 2]
                e20 += Cj[j, 2, 0]
                e10 += Cj[j, 1, 0]
            czx[i], cyx[i] = e20, e10
            # Table 2's limb body in q
            if rule == RULE_MIN:
                cyy[i], cyz[i] = pv[CYY_MIN], pv[CYZ_MIN]
            elif rule == RULE_MAX:
                cyy[i], cyz[i] = pv[CYY_MAX], pv[CYZ_MAX]
            else:
                s = (qi - pv[Q_MIN]) / (pv[Q_MAX] - pv[Q_MIN])
                cyy[i] = pv[CYY_MIN] + s * (pv[CYY_MAX] - pv[CYY_MIN])
                cyz[i] = pv[CYZ_MIN] + s * (pv[CYZ_MAX] - pv[CYZ_MIN])
            if not qi > pv[L0]:
                flags[k] = SHORT
            # Cbar per limb: S joint + P joint (Eq. 32) + limb body + R joint (Eqs. 27-28)
            p_ax = (qi - pv[L0]) / pv[EA] + pv[C_NUT] + pv[C_BEARING] + pv[C_MOTOR_LEAD]
            caa[i] = e22 + p_ax + pv[C_ZZ_LB] + pv[C_ZZ_R]
            ccc[i] = e11 + pv[C_YY_PJ] + cyy[i] + (pv[C_YY_R] + qi * qi * pv[C_XA_R])
            cac[i] = e12 + cyz[i]
            # J (Eq. 12): [s4; c x s4] and [s5; (c - q s4) x s5]
            J[i, 0], J[i, 1], J[i, 2] = s4[i, 0], s4[i, 1], s4[i, 2]
            J[i, 3], J[i, 4], J[i, 5] = _cross(c[i, 0], c[i, 1], c[i, 2], s4[i, 0], s4[i, 1], s4[i, 2])
            J[3 + i, 0], J[3 + i, 1], J[3 + i, 2] = s5[i, 0], s5[i, 1], s5[i, 2]
            J[3 + i, 3], J[3 + i, 4], J[3 + i, 5] = _cross(c[i, 0] - qi * s4[i, 0], c[i, 1] - qi * s4[i, 1], c[i, 2] - qi * s4[i, 2],
                                                           s5[i, 0], s5[i, 1], s5[i, 2])
        if bad:
            flags[k] = SINGULAR
            continue
        if flags[k] != OK:
            continue
        if not _invert(J, A, Ji, perm):
            flags[k] = CONDITION
            continue
        fj = 0.0
        fi = 0.0
        for i in range(6):
            for j in range(6):
                fj += J[i, j] * J[i, j]
                fi += Ji[i, j] * Ji[i, j]
        if not math.sqrt(fj * fi) < MAX_CONDITION:
            flags[k] = CONDITION
            continue
        # the wrenches at P (Eq. 12)
        kw = k if per_pose else 0
        for j in range(6):
            W[0, j] = wrench[kw, j]
        gx, gy, gz = pv[RG0], pv[RG0 + 1] + d, pv[RG0 + 2] - e  # r_G0 - r_P0
        a_0 = cb * gx + 0.0 * gy + sb * gz
        a_2 = -ca * sb * gx + sa * gy + ca * cb * gz
        f = -mP * g
        W[1, 0], W[1, 1], W[1, 2], W[1, 3], W[1, 4], W[1, 5] = 0.0, f, 0.0, -f * a_2, 0.0, f * a_0
        for j in range(6):
            W[2, j] = 0.0
        for i in range(3):
            gx = c[i, 0] - lL * s4[i, 0] + t * nn[i, 0]
            gz = c[i, 2] - lL * s4[i, 2] + t * nn[i, 2]
            bx, by, bz = c[i, 0] - q[i] * s4[i, 0], c[i, 1] - q[i] * s4[i, 1], c[i, 2] - q[i] * s4[i, 2]
            m0, m1, m2 = _cross(bx, by, bz, nn[i, 0], nn[i, 1], nn[i, 2])
            coef = (lL * nn[i, 1] + t * s4[i, 1]) / q[i]
            W[2, 0] += 0.0 - coef * nn[i, 0]
            W[2, 1] += 1.0 - coef * nn[i, 1]
            W[2, 2] += 0.0 - coef * nn[i, 2]
            W[2, 3] += -gz - coef * m0
            W[2, 4] += 0.0 - coef * m1
            W[2, 5] += gx - coef * m2
        f = -mL * g
        for j in range(6):
            W[2, j] *= f
        # Cbar J^-T w per wrench
        for w in range(3):
            for i in range(6):
                s = 0.0
                for j in range(6):
                    s += Ji[j, i] * W[w, j]
                rho[i] = s
            for i in range(3):
                rhs[w, i] = caa[i] * rho[i] + cac[i] * rho[3 + i]
                rhs[w, 3 + i] = cac[i] * rho[i] + ccc[i] * rho[3 + i]
        # rho'' (Eqs. 33-34): the R joint's and the limb body's sag along y4
        for i in range(3):
            load = -mL * g * s5[i, 1]
            sag_r = load * (pv[C_YY_R] + lL * q[i] * pv[C_XA_R])
            sag_lb[i] = _sag(weight, q[i], load, cyy[i], lL)
            rhs[3, i] = 0.0
            rhs[3, 3 + i] = sign * (sag_r + sag_lb[i])
        if completed:
            for i in range(3):
                fx = -mL * g / q[i] * (t * s4[i, 1] + lL * nn[i, 1])  # Eq. (11)
                terms[0, i], terms[0, 3 + i] = czx[i] * fx, cyx[i] * fx
                terms[1, i] = terms[1, 3 + i] = terms[2, i] = terms[2, 3 + i] = 0.0
                if weight == WEIGHT_NONE:
                    continue
                has = cyz[i] != 0.0
                bb = 0.5 * pv[C_ZZ_LB] if has else 0.0
                aa = 2.0 * cyz[i] ** 2 / bb if has else 0.0
                c_yy, c_zz = cyy[i] - aa, pv[C_ZZ_LB] - bb
                if not (c_yy > 0.0 and c_zz > 0.0):
                    flags[k] = SPLIT
                Wa = sign * (-mL * g) * s4[i, 1]
                if weight == WEIGHT_POINT:
                    share = min(lL, q[i]) / q[i]
                else:
                    L = 2.0 * lL
                    share = (L - 0.5 * q[i]) / L if q[i] <= L else 0.5 * L / q[i]
                terms[1, i] = Wa * pv[C_ZZ_R] + Wa * c_zz * share
                # sag(c_beam,yy) - sag(c_y4y4,L_body): the sag is linear in the compliance (EI = q^3 / (3 c)), so
                # this is sag(-a) = sag(c_y4y4,L_body) (-a / c_y4y4,L_body)
                terms[2, 3 + i] = sign * (sag_lb[i] * (-aa / cyy[i]))
            if flags[k] != OK:
                continue
        # $t = J^-1 (...) per part (Eqs. 20-22) and J^-1 delta rho per term; rho'' and the beam split have no
        # rho_ta, the axial sag no rho_tc: only their nonzero half enters
        for i in range(6):
            s0 = s1_ = s2 = 0.0
            for j in range(6):
                s0 += Ji[i, j] * rhs[0, j]
                s1_ += Ji[i, j] * rhs[1, j]
                s2 += Ji[i, j] * rhs[2, j]
            s3 = Ji[i, 3] * rhs[3, 3] + Ji[i, 4] * rhs[3, 4] + Ji[i, 5] * rhs[3, 5]
            t0 = t1 = t2 = 0.0
            if completed:
                for j in range(6):
                    t0 += Ji[i, j] * terms[0, j]
                t1 = Ji[i, 0] * terms[1, 0] + Ji[i, 1] * terms[1, 1] + Ji[i, 2] * terms[1, 2]
                t2 = Ji[i, 3] * terms[2, 3] + Ji[i, 4] * terms[2, 4] + Ji[i, 5] * terms[2, 5]
            if total:  # $t = $t,E + ($t,GP + ($t,GL' + $t,GL'' + terms)), the order of spr3pin.spr3.twists
                gl = s2 + s3
                if completed:
                    gl = gl + ((t0 + t1) + t2)
                out[k, 0, i] = s0 + (s1_ + gl)
            else:
                out[k, 0, i], out[k, 1, i], out[k, 2, i], out[k, 3, i] = s0, s1_, s2, s3
                if completed:
                    out[k, 4, i], out[k, 5, i], out[k, 6, i] = t0, t1, t2
