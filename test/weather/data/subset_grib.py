"""How the two subsets here were cut: whole GRIB messages copied byte for byte from the original file
(eccodes' ``offset`` and ``totalLength`` of each message; NCEP's two-field u/v messages stay whole).

    python subset_grib.py SRC DST 1000,950,900,850    # u, v, gh on those isobaricInhPa levels
"""

import hashlib
import sys

import eccodes as ec


def main(src, dst, levels_text):
    levels = {int(x) for x in levels_text.split(",")}
    raw = open(src, "rb").read()
    out = []
    with open(src, "rb") as fh:
        while True:
            h = ec.codes_grib_new_from_file(fh)
            if h is None:
                break
            short, tol, lev = ec.codes_get(h, "shortName"), ec.codes_get(h, "typeOfLevel"), ec.codes_get(h, "level")
            off, n = int(ec.codes_get(h, "offset", ktype=int)), int(ec.codes_get(h, "totalLength"))
            if short in ("u", "v", "gh") and tol == "isobaricInhPa" and lev in levels:
                out.append(raw[off:off + n])
            ec.codes_release(h)
    open(dst, "wb").write(b"".join(out))
    print(f"{dst}: {len(out)} messages, {sum(map(len, out))} bytes; sha256({src}) = {hashlib.sha256(raw).hexdigest()}")


if __name__ == "__main__":
    main(*sys.argv[1:4])
