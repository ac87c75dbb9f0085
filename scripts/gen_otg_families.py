#!/usr/bin/env python3
"""Generates libs/motion/src/families_gen.hpp: for every profile family of the position
interface (libs/motion/src/position.cpp), the position residual after eliminating the other
equations by hand, written as P(x) + Q(x) w with w^2 = W(x) (W from the family's w2()), and
expanded into polynomial coefficients of x (negative powers cleared). The C++ side squares it
out (P^2 - Q^2 W) and isolates the real roots. The family descriptions below mirror the dur()
functions of position.cpp one to one; regenerate after changing either:

    python3 scripts/gen_otg_families.py > libs/motion/src/families_gen.hpp
"""
import sympy as sp
from sympy.printing.c import C99CodePrinter


class Printer(C99CodePrinter):
    """Small integer powers as products, negative ones as one division."""

    def _print_Pow(self, e):
        b, n = e.base, e.exp
        if n.is_Integer and 1 <= abs(int(n)) <= 6:
            k = abs(int(n))
            base = self.parenthesize(b, 100) if not b.is_Symbol else self._print(b)
            prod = "*".join([base] * k)
            return prod if n > 0 else "(1.0/(%s))" % prod
        if n == sp.Rational(1, 2):
            return "std::sqrt(%s)" % self._print(b)
        return super()._print_Pow(e)

    def _print_Rational(self, e):
        return "%d.0/%d.0" % (e.p, e.q)

p0, v0, a0, pt, vt, at, V, Vmin, A, Am, J, T, dv = sp.symbols(
    "p0 v0 a0 pt vt at V Vmin A Am J T dv", real=True)
x, w = sp.symbols("x w", real=True)
xi = 1 / x
UDDU = [1, 0, -1, 0, -1, 0, 1]
UDUD = [1, 0, -1, 0, 1, 0, -1]


def end_position(pat, t):
    p, v, a = p0, v0, a0
    for i in range(7):
        if t[i] is None:
            continue
        d, jj = t[i], pat[i] * J
        p = p + d * (v + d * (a / 2 + d * jj / 6))
        v = v + d * (a + d * jj / 2)
        a = a + jj * d
    return p


def family(name, pat, t, W=None):
    r = sp.expand(end_position(pat, t) - pt)
    P, Q = sp.S(0), sp.S(0)
    if W is None:
        P = r
    else:
        poly = sp.Poly(r, w)
        for (k,), c in poly.terms():
            if k % 2 == 0:
                P += c * W ** (k // 2)
            else:
                Q += c * W ** ((k - 1) // 2)
        P, Q = sp.expand(P), sp.expand(Q)
    # clear negative powers of x
    def exps(e):
        e = sp.expand(e)
        if e == 0:
            return []
        return [sp.Poly(term.subs(x, sp.Symbol("X")) if False else term, x, 1 / x).degree(1 / x)
                for term in sp.Add.make_args(e)]
    shift = 0
    for e in (P, Q):
        for term in sp.Add.make_args(sp.expand(e)):
            if term == 0:
                continue
            powx = sp.Poly(sp.together(term).as_numer_denom()[1], x).degree()
            shift = max(shift, powx)
    P = sp.expand(P * x ** shift)
    Q = sp.expand(Q * x ** shift)
    pc = sp.Poly(P, x).all_coeffs()[::-1] if P != 0 else []
    qc = sp.Poly(Q, x).all_coeffs()[::-1] if Q != 0 else []
    return name, pc, qc


def fam_list():
    F = []
    N = None
    # step 1
    F.append(family("S1None", UDDU, [(x - a0) / J, N, (x - w) / J, N, N, N, (at - w) / J],
                    x**2 + (at * at - a0 * a0) / 2 - J * dv))
    F.append(family("S1Acc0", UDDU, [(A - a0) / J,
                                     (dv - (2 * A * A - a0 * a0 + at * at) / (2 * J) + x * x / J) / A,
                                     (A - x) / J, N, N, N, (at - x) / J]))
    F.append(family("S1Acc1", UDDU, [(x - a0) / J, N, (x + Am) / J, N, N,
                                     (x * x / J - (a0 * a0 + 2 * Am * Am - at * at) / (2 * J) - dv) / Am,
                                     (at + Am) / J]))
    F.append(family("S1Acc01", UDDU, [(A - a0) / J, x, (A + Am) / J, N, N,
                                      (A * x + ((A * A - a0 * a0) + (A * A - Am * Am) + (at * at - Am * Am)) / (2 * J) - dv) / Am,
                                      (at + Am) / J]))
    # step 2: cruise at a free velocity
    for f1 in (True, False):
        for f2 in (True, False):
            for u in (False, True):
                s = -1 if u else 1
                L2 = A if u else Am
                s2 = -1 if u else 1
                W = None
                if not f1 and not f2:
                    W = s * x**2 + s * (J * (v0 - vt) - a0 * a0 / 2) + at * at / 2
                vp, a1, a2 = x, x, x
                if not f1:
                    vp = v0 + (2 * x * x - a0 * a0) / (2 * J)
                    a1 = x
                    if not f2:
                        a2 = w if u else -w
                elif not f2:
                    a2 = x
                    vp = vt + s2 * ((2 * x * x - at * at) / (2 * J))
                t = [N] * 7
                if f1:
                    t[0] = (A - a0) / J
                    t[1] = (vp - (v0 + (2 * A * A - a0 * a0) / (2 * J))) / A
                    t[2] = A / J
                else:
                    t[0] = (a1 - a0) / J
                    t[2] = a1 / J
                if f2:
                    t[4] = L2 / J
                    t[5] = (s2 * (vp - vt) - (2 * L2 * L2 - at * at) / (2 * J)) / L2
                    t[6] = (L2 + s2 * at) / J
                else:
                    t[4] = -s2 * a2 / J
                    t[6] = s2 * (at - a2) / J
                t[3] = T - sum(e for e in t if e is not None)
                name = "S2Cruise_%d%d%d" % (f1, f2, u)
                F.append(family(name, UDUD if u else UDDU, t, W))
    # plateau at a free level x, second peak a2 = x + w
    a2 = x + w
    t = [(x - a0) / J, N, (x - a2) / J, N, N, N, (at - a2) / J]
    t[1] = T - (t[0] + t[2] + t[6])
    F.append(family("S2PlateauFirst", UDDU, t,
                    (J * T - (at - a0)) * x + (at * at - a0 * a0) / 2 - J * dv))
    a1 = x + w
    t = [(a1 - a0) / J, N, (a1 - x) / J, N, N, N, (at - x) / J]
    t[5] = T - (t[0] + t[2] + t[6])
    F.append(family("S2PlateauSecond", UDDU, t,
                    ((at - a0) - J * T) * x + (-(at * at - a0 * a0) / 2 + J * dv)))
    # first plateau free a1 = y - Am, second at the limit
    y = x
    a1 = y - Am
    t = [(a1 - a0) / J, N, y / J, N, N, N, (at + Am) / J]
    rest = T - (t[0] + t[2] + t[6])
    stuff = (2 * a1 * a1 - a0 * a0 - 2 * Am * Am + at * at) / (2 * J) - Am * rest
    t[1] = (dv - stuff) * xi
    t[5] = rest - t[1]
    F.append(family("S2PlateauFreeLimit", UDDU, t))
    a2 = A - y
    t = [(A - a0) / J, N, y / J, N, N, N, (at - a2) / J]
    rest = T - (t[0] + t[2] + t[6])
    stuff = (2 * A * A - a0 * a0 + at * at - 2 * a2 * a2) / (2 * J) + A * rest
    t[5] = (stuff - dv) * xi
    t[1] = rest - t[5]
    F.append(family("S2PlateauLimitFree", UDDU, t))
    # four ramps
    k = (J * T + a0 + at) / 2
    a1 = k - y
    a2 = (2 * J * dv + a0 * a0 + at * at - 2 * a1 * a1 - 2 * y * y) * (xi / 4)
    a3 = a2 + y
    F.append(family("S2FourRamps", UDUD, [(a1 - a0) / J, N, (a1 - a2) / J, N, (a3 - a2) / J, N,
                                          (a3 - at) / J]))
    # UDUD with plateaus at +A
    K = A * A - a0 * a0 + 2 * J * A * T - 2 * A * (2 * A - a0 - at) + A * A - at * at - 2 * J * dv
    a3 = A + w
    t = [(A - a0) / J, N, (A - x) / J, N, (a3 - x) / J, N, (a3 - at) / J]
    t[1] = T - (t[0] + t[2] + t[4] + t[6])
    F.append(family("S2UdudAcc0", UDUD, t, x * x - 2 * A * x + A * A - K / 2))
    K = 2 * A * A - a0 * a0 - at * at + 2 * J * A * T - 2 * A * (2 * A - a0 - at) - 2 * J * dv
    a2 = A + w
    t = [(x - a0) / J, N, (x - a2) / J, N, (A - a2) / J, N, (A - at) / J]
    t[5] = T - (t[0] + t[2] + t[4] + t[6])
    F.append(family("S2UdudAcc1", UDUD, t, x * x - 2 * A * x + A * A + K / 2))
    K2 = ((A * A - a0 * a0) / 2 + J * A * T - A * (4 * A - a0 - at) + A * A + (A * A - at * at) / 2
          - J * dv)
    a2 = A + w
    t = [(A - a0) / J, x, (A - a2) / J, N, (A - a2) / J, N, (A - at) / J]
    t[5] = T - (t[0] + t[1] + t[2] + t[4] + t[6])
    F.append(family("S2UdudAcc01", UDUD, t, K2 + A * A))
    return F


def main():
    out = []
    out.append("#pragma once")
    out.append("// GENERATED by scripts/gen_otg_families.py from the family descriptions there (mirrors")
    out.append("// position.cpp); do not edit. For each family: the position residual as P(x) + Q(x) w,")
    out.append("// w^2 = W(x), as ascending polynomial coefficients of x (negative powers cleared).")
    out.append("// clang-format off")
    out.append("namespace trackpick::motion::detail {")
    out.append("struct FamilyPoly {")
    out.append("  double P[16];")
    out.append("  double Q[16];")
    out.append("  int np = 0, nq = 0;")
    out.append("};")
    syms = {"p0": "c.p0", "v0": "c.v0", "a0": "c.a0", "pt": "c.pt", "vt": "c.vt", "at": "c.at",
            "V": "c.V", "Vmin": "c.Vmin", "A": "c.A", "Am": "c.Am", "J": "c.J", "T": "c.T",
            "dv": "c.dv"}
    for name, pc, qc in fam_list():
        exprs = list(pc) + list(qc)
        used = set()
        for e in exprs:
            used |= {str(s) for s in sp.sympify(e).free_symbols}
        repl, red = sp.cse(exprs, symbols=sp.numbered_symbols("k"), optimizations="basic")
        out.append("template <class Ctx>")
        out.append("inline void poly_%s(const Ctx& c, FamilyPoly& o) {" % name)
        for s in sorted(used):
            out.append("  const double %s = %s;" % (s, syms[s]))
        pr = Printer()

        def code(e):
            return pr.doprint(e)
        for sym, e in repl:
            out.append("  const double %s = %s;" % (sym, code(e)))
        for i in range(len(pc)):
            out.append("  o.P[%d] = %s;" % (i, code(red[i])))
        for i in range(len(qc)):
            out.append("  o.Q[%d] = %s;" % (i, code(red[len(pc) + i])))
        out.append("  o.np = %d;" % len(pc))
        out.append("  o.nq = %d;" % len(qc))
        out.append("}")
    out.append("}  // namespace trackpick::motion::detail")
    out.append("// clang-format on")
    print("\n".join(out))


if __name__ == "__main__":
    main()
