"""A compact text heat map of an ARPlace, for terminals (fits in 80 columns).

Rows run along the edge (y, top is high y), columns away from it (x, the table on the right);
each printed block of two characters averages a square of cells. ' ' is P < 0.05, '.' below 0.2,
a digit the tenth of P (2 to 9), '#' at least 0.95; '**' marks the best cell's block, '|' the
table edge and 'o' an object, in the table column at its row.
"""

from __future__ import annotations

import math

import numpy as np

from arplace.online.place import ARPlace


def symbol(p: float) -> str:
    """The character of a probability."""
    if p < 0.05:
        return " "
    if p < 0.2:
        return "."
    if p >= 0.95:
        return "#"
    return str(min(int(p * 10), 9))


def text_map(place: ARPlace, width: int = 78) -> str:
    """The heat map of `place` in at most `width` columns."""
    nx, ny = place.shape
    margin = 8 + 4                                     # y labels on the left, table on the right
    block = 1
    while math.ceil(nx / block) * 2 + margin > width and block < max(nx, 1):
        block += 1
    bx, by = math.ceil(nx / block), math.ceil(ny / block)
    pad = np.full((bx * block, by * block), np.nan)
    pad[:nx, :ny] = place.probabilities
    means = np.nanmean(pad.reshape(bx, block, by, block), axis=(1, 3))
    bi, bj = place.best_cell()  # the cell `best()` reports, not numpy's first maximum
    best = (bi // block, bj // block)
    obj_rows = {}
    for o in place.objects:
        j = int(math.floor((o[1] - place.ys[0] + place.cell / 2) / (place.cell * block)))
        obj_rows[j] = "o"
    x, y, p = place.best()
    lines = [f"ARPlace {place.arm}: best P {p:.2f} at ({x:.3f}, {y:.3f}) m; "
             f"{place.cell * 100:g} cm cells, {block}x{block} a block"]
    for j in range(by - 1, -1, -1):
        yc = place.ys[0] + (j * block + (block - 1) / 2) * place.cell
        row = "".join("**" if (i, j) == best else symbol(means[i, j]) * 2 for i in range(bx))
        table = "|" + (f" {obj_rows[j]}" if j in obj_rows else "")
        lines.append(f"{yc:7.2f} {row}{table}")
    x_lo, x_hi = place.xs[0] - place.cell / 2, place.xs[-1] + place.cell / 2
    lines.append(f"{'':8}{'-' * (2 * bx)}+")
    lines.append(f"{'':8}x {x_lo:.2f}{'':{max(2 * bx - 12, 1)}}{x_hi:.2f} m")
    lines.append("        ' ' <0.05  '.' <0.2  2-9 tenths  '#' >=0.95  '**' best")
    lines.append("        '|' the table edge (x = 0)  'o' the object, in the table")
    return "\n".join(lines)
