"""Chebyshev coefficients of (1 + 2w) erfcx(w) in t = (w - L)/(w + L) on [1, 6.5].

Prints the Python literal pasted into jaxbc/special.py. Usage:
    python scripts/make_erfcx_coefficients.py
"""

import mpmath as mp

mp.mp.dps = 40
L, W_LO, W_HI = mp.mpf("2.5"), mp.mpf(1), mp.mpf("6.5")


def g(t):
    w = L * (1 + t) / (1 - t)
    return (1 + 2 * w) * mp.exp(w * w) * mp.erfc(w)


def main():
    lo, hi = (W_LO - L) / (W_LO + L), (W_HI - L) / (W_HI + L)
    for name, deg in (("_ERFCX_F64", 16), ("_ERFCX_F32", 8)):
        poly, err = mp.chebyfit(g, [lo, hi], deg, error=True)
        print(f"# max abs error {mp.nstr(err, 3)} on g ~ 1.1")
        print(f"{name} = (")
        for c in poly:
            print(f"    {mp.nstr(c, 20, min_fixed=-1, max_fixed=1)},")
        print(")")


if __name__ == "__main__":
    main()
