"""Run ezc3d on one file in a child process: ``python _c3d_child.py IN.c3d OUT.npz``.

ezc3d is C++ and can crash or hang on a damaged file; isolating it keeps imubench's
promise that bad input gives an error, never a crash. Exit 0 with OUT.npz written, or
exit 3 with the reader's message on stderr.
"""

import sys

import numpy as np


def main(src: str, dst: str) -> int:
    import ezc3d

    try:
        c = ezc3d.c3d(src)
        point = c["parameters"]["POINT"]
        np.savez(
            dst,
            points=np.asarray(c["data"]["points"], dtype=float),
            labels=np.array([str(s) for s in point["LABELS"]["value"]], dtype=str),
            rate=np.asarray(point["RATE"]["value"], dtype=float),
            units=np.array([str(s) for s in point["UNITS"]["value"]] if "UNITS" in point else [], dtype=str),
            first_frame=np.int64(c["header"]["points"]["first_frame"]),
        )
    except Exception as err:  # any failure of the reader is reported to the parent as text
        print(f"{type(err).__name__}: {str(err).splitlines()[0] if str(err) else ''}"[:300], file=sys.stderr)
        return 3
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1], sys.argv[2]))
