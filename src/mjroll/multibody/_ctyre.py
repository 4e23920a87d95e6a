"""Compiled inner loop of the tyre force element (:class:`mjroll.multibody.tyre_element.TyreSet`).

The element's arithmetic per wheel and step (contact geometry, slip states, forces,
torques, powers) is the same as the Python path of ``TyreSet.apply``, written in C in the
same order of operations (and compiled without floating-point contraction), so both give
the same numbers; the tyre model itself (its fast path, any Python callable) is still
called from Python between the two C phases:

    phase1   geometry, velocities, slip states -> the tyre model's inputs per wheel
    (Python) the tyre model for the wheels due at this step
    phase2   held outputs for the other wheels, forces -> xfrc_applied, powers, sums

The library is built on first use with the system C compiler (``cc``, or ``$CC``) into the
cache directory (``MJROLL_CACHE_DIR``, else ``~/.cache/mjroll``), under a name that hashes
the source and the flags. Without a compiler, or with ``MJROLL_PURE_PYTHON=1``,
:func:`library` returns None and the element runs its Python path.
"""

from __future__ import annotations

import ctypes
import hashlib
import os
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

# layout of the work array W (doubles); per-wheel blocks of N_SCR scratch values
CFG = ("R0", "kr", "cr", "ckap", "sx", "sy", "mu", "clx", "cly", "vlow", "vramp", "cstiff",
       "road", "every", "linear", "n")
N_CFG = 16
N_SCR = 40
N_STATE = 15

C_SOURCE = r"""
#include <math.h>
#include <stdint.h>

#define NCFG 16
#define NSCR 40
#define NSTATE 15
/* W: cfg[16] | flip[n] | com_at_anchor[n] | drive[n] | ux[n] | uy[n] | tin[5n] | tout[4n]
      | hold[4n] | state[15n] | sum_p[6] | lsum[n] | pw[6] | scr[NSCR n] */
typedef struct { int flip, caa, drv, ux, uy, tin, tout, hold, state, sump, lsum, pw, scr; } lay_t;
static lay_t layout(int n) {
    lay_t L; int o = NCFG;
    L.flip = o; o += n; L.caa = o; o += n; L.drv = o; o += n; L.ux = o; o += n;
    L.uy = o; o += n; L.tin = o; o += 5 * n; L.tout = o; o += 4 * n; L.hold = o; o += 4 * n;
    L.state = o; o += NSTATE * n; L.sump = o; o += 6; L.lsum = o; o += n; L.pw = o; o += 6;
    L.scr = o; return L;
}
int mjroll_tyre_size(int n) { lay_t L = layout(n); return L.scr + NSCR * n; }

/* P: per wheel xanchor, xaxis, cvel, xipos, xfrc; then com, chassis cvel, chassis xfrc,
   chassis xmat */
void mjroll_tyre_phase1(const uint64_t* P, double* W, double dt) {
    const int n = (int)W[15];
    const lay_t L = layout(n);
    const double R0 = W[0], kr = W[1], cr = W[2], ckap = W[3], sx = W[4], sy = W[5];
    const double mu = W[6], clx = W[7], vlow = W[9], road = W[12];
    const double* com = (const double*)P[5 * n];
    const double cm0 = com[0], cm1 = com[1], cm2 = com[2];
    for (int i = 0; i < n; i++) {
        const double* xa = (const double*)P[5 * i];
        const double* xs = (const double*)P[5 * i + 1];
        const double* cv = (const double*)P[5 * i + 2];
        double* S = W + L.scr + NSCR * i;
        double* tin = W + L.tin + 5 * i;
        double c0 = xa[0], c1 = xa[1], c2 = xa[2];
        double s0 = xs[0], s1 = xs[1], s2 = xs[2];
        if (W[L.flip + i] != 0.0) { s0 = -s0; s1 = -s1; s2 = -s2; }
        double w0 = cv[0], w1 = cv[1], w2 = cv[2], v0 = cv[3], v1 = cv[4], v2 = cv[5];
        double nrm = sqrt(s1 * s1 + s0 * s0);
        double xt0 = s1 / nrm;
        double xt1 = -s0 / nrm;
        double d0 = -s2 * xt1;
        double d1 = s2 * xt0;
        double d2 = s0 * xt1 - s1 * xt0;
        double cosg = -d2;
        double h = (c2 - road) / cosg;
        double delta = R0 - h;
        S[0] = c0; S[1] = c1; S[2] = c2; S[3] = s0; S[4] = s1; S[5] = s2;
        S[6] = w0; S[7] = w1; S[8] = w2; S[9] = xt0; S[10] = xt1; S[11] = h; S[12] = delta;
        if (delta <= 0.0) {
            S[39] = 1.0;   /* airborne */
            W[L.ux + i] = 0.0;
            W[L.uy + i] = 0.0;
            tin[4] = 0.0;
            continue;
        }
        S[39] = 0.0;
        double P0 = c0 + h * d0;
        double P1 = c1 + h * d1;
        double r0 = P0 - cm0, r1 = P1 - cm1, r2 = road - cm2;
        double vp0 = v0 + w1 * r2 - w2 * r1;
        double vp1 = v1 + w2 * r0 - w0 * r2;
        double vp2 = v2 + w0 * r1 - w1 * r0;
        double q0 = c0 - cm0, q1 = c1 - cm1, q2 = c2 - cm2;
        double vc0 = v0 + w1 * q2 - w2 * q1;
        double vc1 = v1 + w2 * q0 - w0 * q2;
        double vc2 = v2 + w0 * q1 - w1 * q0;
        double Vx = vc0 * xt0 + vc1 * xt1;
        double vsx = vp0 * xt0 + vp1 * xt1;
        double vsy = -vp0 * xt1 + vp1 * xt0;
        double ddelta = -vc2 / cosg;
        double fzr = kr * delta + cr * ddelta;
        double fz = fzr > 0.0 ? fzr : 0.0;
        double aVx = Vx >= 0.0 ? Vx : -Vx;
        double ux = (W[L.ux + i] - vsx * dt) / (1.0 + aVx * dt / sx);
        double klong = ckap * fz / sx;
        double fmax = mu * fz;
        if (klong * (ux >= 0.0 ? ux : -ux) > fmax)
            ux = klong > 0.0 ? copysign(fmax / klong, ux) : 0.0;
        W[L.ux + i] = ux;
        double lowf, fx;
        if (aVx < vlow) { lowf = 1.0 - aVx / vlow; fx = klong * ux - clx * lowf * vsx; }
        else { lowf = 0.0; fx = klong * ux; }
        double uy = (W[L.uy + i] - vsy * dt) / (1.0 + aVx * dt / sy);
        if (uy > sy) uy = sy; else if (uy < -sy) uy = -sy;
        W[L.uy + i] = uy;
        double alpha = atan(uy / sy);
        double sg = -(d0 * -xt1 + d1 * xt0);
        double gamma = asin(sg < 1.0 ? sg : 1.0);
        S[13] = P0; S[14] = P1; S[15] = vp2; S[16] = vsx; S[17] = vsy; S[18] = Vx;
        S[19] = ddelta; S[20] = fzr; S[21] = fz; S[22] = fx; S[23] = lowf; S[24] = fmax;
        S[25] = alpha; S[26] = gamma; S[27] = aVx;
        tin[0] = fz; tin[1] = aVx; tin[2] = alpha; tin[3] = gamma; tin[4] = 1.0;
    }
}

/* The EBM table lookup of mjroll.tyre.fast.EBMTable.fast, the same operations in the same
   order. T: header (see EBMKernel in _ctyre.py), then fz nodes, 1/dfz, alpha nodes,
   1/dalpha, 1/dalpha^2, lat (nfz na ng 9), vert (nfz nh 4). Inputs finite, fz > 0. */
static void ebm_eval(const double* T, double fz, double speed, double slip, double camber,
                     double* out) {
    const int nfz = (int)T[0], na = (int)T[1], ng = (int)T[2], nh = (int)T[3];
    const double fz_max = T[4], inv_fzmax = T[5], f_last = T[6], a_max = T[7];
    const double inv_a = T[8], a_last = T[9], inv_g = T[10], g0 = T[11], inv_ramp = T[12];
    const double g_last = T[13], h_last = T[14];
    const double* fn = T + 16;
    const double* inv_dfz = fn + nfz;
    const double* an = inv_dfz + (nfz - 1);
    const double* inv_da = an + na;
    const double* inv_da2 = inv_da + (na - 1);
    const double* lat = inv_da2 + (na - 1);
    const double* vert = lat + (int64_t)nfz * na * ng * 9;
    const int sa = ng, sf = na * ng;
    double sp = speed >= 0.0 ? speed : -speed;
    double sgn, aa, gg;
    if (slip < 0.0) { sgn = -1.0; aa = -slip; gg = -camber; }
    else { sgn = 1.0; aa = slip; gg = camber; }
    int i = fz < fz_max ? (int)(sqrt(fz * inv_fzmax) * f_last) : nfz - 2;
    if (i > nfz - 2) i = nfz - 2;
    double tf = (fz - fn[i]) * inv_dfz[i];
    double cos_a = cos(aa);
    if (aa > a_max) aa = a_max;
    int j = (int)(sqrt(aa * inv_a) * a_last);
    if (j > na - 2) j = na - 2;
    double anj = an[j];
    double ta = (aa - anj) * inv_da[j];
    double ta2 = (aa * aa - anj * anj) * inv_da2[j];
    double u = (gg - g0) * inv_g;
    if (u < 0.0) u = 0.0; else if (u > g_last) u = g_last;
    int k = (int)u;
    if (k > ng - 2) k = ng - 2;
    double tg = u - k;
    int n = i * sf + j * sa + k;
    const double *c000 = lat + 9 * n, *c001 = lat + 9 * (n + 1);
    const double *c010 = lat + 9 * (n + sa), *c011 = lat + 9 * (n + sa + 1);
    const double *c100 = lat + 9 * (n + sf), *c101 = lat + 9 * (n + sf + 1);
    const double *c110 = lat + 9 * (n + sf + sa), *c111 = lat + 9 * (n + sf + sa + 1);
    double uf = 1.0 - tf, ua_ = 1.0 - ta, ug = 1.0 - tg;
    double w00 = uf * ua_, w01 = uf * ta, w10 = tf * ua_, w11 = tf * ta;
    double w000 = w00 * ug, w001 = w00 * tg, w010 = w01 * ug, w011 = w01 * tg;
    double w100 = w10 * ug, w101 = w10 * tg, w110 = w11 * ug, w111 = w11 * tg;
#define SUM8(q) (w000 * c000[q] + w001 * c001[q] + w010 * c010[q] + w011 * c011[q] \
                 + w100 * c100[q] + w101 * c101[q] + w110 * c110[q] + w111 * c111[q])
    double f0 = SUM8(0), f1 = SUM8(1), m0 = SUM8(2), m1 = SUM8(3);
    double s = tanh(sp * inv_ramp), r = 0.0;
    if (s < 1.0) {
        r = 1.0 - s;
        f0 += r * SUM8(6);
        m0 += r * SUM8(7);
    }
    w00 = uf * (1.0 - ta2); w01 = uf * ta2; w10 = tf * (1.0 - ta2); w11 = tf * ta2;
    w000 = w00 * ug; w001 = w00 * tg; w010 = w01 * ug; w011 = w01 * tg;
    w100 = w10 * ug; w101 = w10 * tg; w110 = w11 * ug; w111 = w11 * tg;
    double d0 = SUM8(4), d1 = SUM8(5);
    if (s < 1.0) d0 += r * SUM8(8);
#undef SUM8
    u = (gg >= 0.0 ? gg : -gg) * inv_g;
    if (u > h_last) u = h_last;
    int kh = (int)u;
    if (kh > nh - 2) kh = nh - 2;
    double th = u - kh;
    int nv = i * nh + kh;
    const double *e00 = vert + 4 * nv, *e01 = vert + 4 * (nv + 1);
    const double *e10 = vert + 4 * (nv + nh), *e11 = vert + 4 * (nv + nh + 1);
    double v00 = uf * (1.0 - th), v01 = uf * th, v10 = tf * (1.0 - th), v11 = tf * th;
    double frr, loss;
    if (sp > 0.0) {
        double vx = sp * cos_a;
        frr = (s * (v00 * e00[0] + v01 * e01[0] + v10 * e10[0] + v11 * e11[0])
               + vx * (v00 * e00[1] + v01 * e01[1] + v10 * e10[1] + v11 * e11[1]
                       + vx * (v00 * e00[2] + v01 * e01[2] + v10 * e10[2] + v11 * e11[2])));
        if (frr < 0.0) frr = 0.0;
        loss = frr * vx + sp * (d0 + d1 * sp);
        if (loss < 0.0) loss = 0.0;
    } else {
        frr = loss = 0.0;
    }
    out[0] = frr; out[1] = sgn * (f0 + f1 * sp); out[2] = sgn * (m0 + m1 * sp); out[3] = loss;
}

void mjroll_ebm_eval(const double* T, const double* in, double* out) {
    ebm_eval(T, in[0], in[1], in[2], in[3], out);
}

/* The tyre model in C for the wheels of cmask (T an EBM table): the outputs go to tout and
   the wheels join mask. A wheel whose inputs are not finite is left to Python (which
   raises the tyre model's error); fz <= 0 gives zeros, as the Python fast path. */
int mjroll_tyre_ctyre(const double* T, double* W, int cmask) {
    const int n = (int)W[15];
    const lay_t L = layout(n);
    int done = 0;
    for (int i = 0; i < n; i++) {
        if (!(cmask & (1 << i))) continue;
        const double* tin = W + L.tin + 5 * i;
        if (tin[4] == 0.0) continue;   /* airborne: not evaluated */
        double* to = W + L.tout + 4 * i;
        if (!(isfinite(tin[0]) && isfinite(tin[1]) && isfinite(tin[2]) && isfinite(tin[3])))
            continue;
        if (!(tin[0] > 0.0)) { to[0] = to[1] = to[2] = to[3] = 0.0; }
        else ebm_eval(T, tin[0], tin[1], tin[2], tin[3], to);
        done |= 1 << i;
    }
    return done;
}

/* mask: bit i set = the tyre outputs of wheel i are in tout (evaluated now) */
void mjroll_tyre_phase2(const uint64_t* P, double* W, int mask, int record) {
    const int n = (int)W[15];
    const lay_t L = layout(n);
    const double cr = W[2], cly = W[8], vramp = W[10], cstiff = W[11], road = W[12];
    const int every = (int)W[13], linear = W[14] != 0.0;
    double p_rr = 0.0, p_sx = 0.0, p_sy = 0.0, p_v = 0.0, p_vd = 0.0, p_dr = 0.0;
    double rt0 = 0.0, rt1 = 0.0, rt2 = 0.0;
    const double* wc = (const double*)P[5 * n + 1];
    double hx = 1.0, hy = 0.0;
    if (record) {
        const double* R = (const double*)P[5 * n + 3];
        hx = R[0]; hy = R[3];
        double hn = sqrt(hx * hx + hy * hy);
        hx /= hn; hy /= hn;
    }
    for (int i = 0; i < n; i++) {
        double* S = W + L.scr + NSCR * i;
        double* xf = (double*)P[5 * i + 4];
        double* st = W + L.state + NSTATE * i;
        double s0 = S[3], s1 = S[4], s2 = S[5], w0 = S[6], w1 = S[7], w2 = S[8];
        double xt0 = S[9], xt1 = S[10], h = S[11];
        double tq = W[L.drv + i];
        if (tq != 0.0) {
            rt0 -= tq * s0; rt1 -= tq * s1; rt2 -= tq * s2;
            p_dr += tq * ((w0 - wc[0]) * s0 + (w1 - wc[1]) * s1 + (w2 - wc[2]) * s2);
        }
        if (S[39] != 0.0) {
            xf[0] = xf[1] = xf[2] = 0.0;
            xf[3] = tq * s0; xf[4] = tq * s1; xf[5] = tq * s2;
            if (record) {
                for (int k = 0; k < 11; k++) st[k] = 0.0;
                st[11] = xt0; st[12] = xt1; st[13] = hx; st[14] = hy;
            }
            continue;
        }
        double P0 = S[13], P1 = S[14], vp2 = S[15], vsx = S[16], vsy = S[17], Vx = S[18];
        double ddelta = S[19], fzr = S[20], fz = S[21], fx = S[22], lowf = S[23];
        double fmax = S[24], alpha = S[25], gamma = S[26], aVx = S[27];
        double frr, fy, mz, loss;
        double* hold = W + L.hold + 4 * i;
        if (mask & (1 << i)) {
            const double* to = W + L.tout + 4 * i;
            frr = to[0]; fy = to[1]; mz = to[2]; loss = to[3];
            if (every > 1) {
                double ifz = fz > 0.0 ? 1.0 / fz : 0.0;
                hold[0] = frr * ifz; hold[1] = fy * ifz; hold[2] = mz * ifz;
                hold[3] = aVx > 1e-6 ? loss * ifz / aVx : 0.0;
            }
        } else {
            frr = hold[0] * fz; fy = hold[1] * fz; mz = hold[2] * fz;
            loss = hold[3] * fz * aVx;
        }
        if (linear) fy = cstiff * fz * alpha;
        if (lowf != 0.0) fy -= cly * lowf * vsy;
        double ft2 = fx * fx + fy * fy;
        if (ft2 > fmax * fmax && ft2 > 0.0) {
            double sc = fmax / sqrt(ft2);
            fx *= sc; fy *= sc;
        }
        double F0 = fx * xt0 - fy * xt1;
        double F1 = fx * xt1 + fy * xt0;
        double omega_s = w0 * s0 + w1 * s1 + w2 * s2;
        double ramp = Vx / vramp;
        if (ramp > 1.0) ramp = 1.0; else if (ramp < -1.0) ramp = -1.0;
        double mrr = -frr * h * ramp;
        double mt = mrr + tq;
        double a0, a1, a2;
        if (W[L.caa + i] != 0.0) {
            a0 = P0 - S[0]; a1 = P1 - S[1]; a2 = road - S[2];
        } else {
            const double* g = (const double*)P[5 * i + 3];
            a0 = P0 - g[0]; a1 = P1 - g[1]; a2 = road - g[2];
        }
        xf[0] = F0; xf[1] = F1; xf[2] = fz;
        xf[3] = a1 * fz - a2 * F1 + mt * s0;
        xf[4] = a2 * F0 - a0 * fz + mt * s1;
        xf[5] = a0 * F1 - a1 * F0 + mt * s2 + mz;
        p_rr += mrr * omega_s;
        p_sx += fx * vsx;
        p_sy += fy * vsy + mz * w2;
        p_v += fz * vp2;
        if (fzr > 0.0) p_vd -= cr * ddelta * ddelta;
        if (record) {
            st[0] = fz; st[1] = fx; st[2] = fy; st[3] = frr; st[4] = mz; st[5] = loss;
            st[6] = alpha; st[7] = gamma; st[8] = S[12]; st[9] = Vx; st[10] = omega_s;
            st[11] = xt0; st[12] = xt1; st[13] = hx; st[14] = hy;
        }
        W[L.lsum + i] += loss;
    }
    double* cx = (double*)P[5 * n + 2];
    cx[3] = rt0; cx[4] = rt1; cx[5] = rt2;
    double* pw = W + L.pw;
    pw[0] = p_dr; pw[1] = p_rr; pw[2] = p_sx; pw[3] = p_sy; pw[4] = p_v; pw[5] = p_vd;
    double* sp = W + L.sump;
    sp[0] += p_dr; sp[1] += p_rr; sp[2] += p_sx; sp[3] += p_sy; sp[4] += p_v; sp[5] += p_vd;
}

/* Energy sums of the simulation loop over one step: Q = {qfrc_constraint, qfrc_damper,
   qvel} (nv each), spin = the dofs of the brakes. acc[0] += brake power, acc[1] += the
   other constraint forces' power, acc[2] += the dampers' power. */
void mjroll_dof_powers(const uint64_t* Q, const int64_t* spin, int64_t nspin, int64_t nv,
                       double* acc) {
    const double* qc = (const double*)Q[0];
    const double* qd = (const double*)Q[1];
    const double* qv = (const double*)Q[2];
    double pb = 0.0, pc = 0.0, pd = 0.0;
    for (int64_t k = 0; k < nspin; k++) pb += qc[spin[k]] * qv[spin[k]];
    for (int64_t i = 0; i < nv; i++) { pc += qc[i] * qv[i]; pd += qd[i] * qv[i]; }
    acc[0] += pb;
    acc[1] += pc - pb;
    acc[2] += pd;
}
"""

FLAGS = ["-O2", "-shared", "-fPIC", "-ffp-contract=off", "-fno-fast-math"]


def layout(n: int) -> dict:
    """Offsets of the blocks of the work array (as the C ``layout``)."""
    o = N_CFG
    out = {}
    for name, size in (("flip", n), ("caa", n), ("drv", n), ("ux", n), ("uy", n),
                       ("tin", 5 * n), ("tout", 4 * n), ("hold", 4 * n),
                       ("state", N_STATE * n), ("sump", 6), ("lsum", n), ("pw", 6)):
        out[name] = o
        o += size
    out["scr"] = o
    out["size"] = o + N_SCR * n
    return out


_LIB = None
_TRIED = False


def _cache_dir() -> Path | None:
    root = os.environ.get("MJROLL_CACHE_DIR")
    if root == "":
        return Path(tempfile.gettempdir()) / f"mjroll-{os.getuid() if hasattr(os, 'getuid') else 0}"
    if root is None:
        base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
        root = os.path.join(base, "mjroll")
    return Path(root)


def _build() -> ctypes.CDLL | None:
    cc = os.environ.get("CC") or shutil.which("cc") or shutil.which("gcc")
    if not cc:
        return None
    key = hashlib.sha256((C_SOURCE + " ".join(FLAGS) + cc + sys.platform).encode()).hexdigest()
    d = _cache_dir()
    lib = d / f"ctyre_{key[:20]}.so"
    if not lib.is_file():
        d.mkdir(parents=True, exist_ok=True)
        with tempfile.TemporaryDirectory(dir=d) as tmp:
            src = Path(tmp) / "ctyre.c"
            src.write_text(C_SOURCE)
            out = Path(tmp) / "ctyre.so"
            subprocess.run([cc, *FLAGS, "-o", str(out), str(src), "-lm"], check=True,
                           capture_output=True, timeout=120)
            os.replace(out, lib)   # atomic: another process may build the same file
    L = ctypes.CDLL(str(lib))
    L.mjroll_tyre_size.restype = ctypes.c_int
    L.mjroll_tyre_size.argtypes = [ctypes.c_int]
    L.mjroll_tyre_phase1.restype = None
    L.mjroll_tyre_phase2.restype = None
    L.mjroll_dof_powers.restype = None
    L.mjroll_ebm_eval.restype = None
    L.mjroll_tyre_ctyre.restype = ctypes.c_int
    return L


def ebm_table_array(table):
    """The work table of ``mjroll_ebm_eval`` for an :class:`mjroll.tyre.fast.EBMTable`
    (the constants of its ``fast`` closure, then its node and table arrays)."""
    import numpy as np

    grid = table.grid
    nfz, na, ng = table.lat.shape[:3]
    nh = table.vert.shape[1]
    fn = [float(x) for x in table.fz_nodes]
    an = [float(x) for x in table.alpha_nodes]
    head = [nfz, na, ng, nh, grid.fz_max_N, 1.0 / grid.fz_max_N, nfz - 1.0,
            grid.alpha_max_rad, 1.0 / grid.alpha_max_rad, na - 1.0, 1.0 / grid.gamma_step_rad,
            float(table.gamma_nodes[0]), 1.0 / table.v_ramp_mps, ng - 1.0, nh - 1.0, 0.0]
    parts = [head, fn, [1.0 / (fn[q + 1] - fn[q]) for q in range(nfz - 1)], an,
             [1.0 / (an[q + 1] - an[q]) for q in range(na - 1)],
             [1.0 / (an[q + 1] ** 2 - an[q] ** 2) for q in range(na - 1)]]
    return np.concatenate([np.asarray(p, dtype=float) for p in parts]
                          + [np.ascontiguousarray(table.lat, dtype=float).ravel(),
                             np.ascontiguousarray(table.vert, dtype=float).ravel()])


class DofPowers:
    """Per-step energy sums of the loop in C (see ``mjroll_dof_powers``): ``acc`` holds the
    sums of the brake power, the other constraint forces' power and the dampers' power."""

    def __init__(self, lib, data, spin_dofs):
        import numpy as np

        self._keep = (data.qfrc_constraint, data.qfrc_damper, data.qvel)
        self._Q = np.array([a.ctypes.data for a in self._keep], dtype=np.uint64)
        self._spin = np.array(spin_dofs, dtype=np.int64)
        self.acc = np.zeros(3)
        self._args = (ctypes.c_void_p(self._Q.ctypes.data),
                      ctypes.c_void_p(self._spin.ctypes.data), ctypes.c_int64(len(spin_dofs)),
                      ctypes.c_int64(data.qvel.shape[0]), ctypes.c_void_p(self.acc.ctypes.data))
        self._fn = lib.mjroll_dof_powers

    def __call__(self) -> None:
        self._fn(*self._args)


def library() -> ctypes.CDLL | None:
    """The compiled element (built on first use), or None (no compiler, build failed, or
    ``MJROLL_PURE_PYTHON=1``)."""
    global _LIB, _TRIED
    if os.environ.get("MJROLL_PURE_PYTHON", "") not in ("", "0"):
        return None
    if not _TRIED:
        _TRIED = True
        try:
            _LIB = _build()
        except (OSError, subprocess.SubprocessError):
            _LIB = None
    return _LIB
