#!/usr/bin/python3
"""Render a dump grain/vtk frame to a PNG with matplotlib (no ParaView needed).

Reads FILE.pvtu (grains) and, if present, FILE_cracks.pvtu (broken facets) as written by
LAMMPS' dump grain/vtk of LDEM, and draws a cut-away view: the grains whose centroid lies
behind the cut plane (normal --cut, through --origin) seen from in front of it, coloured
by a cell field (default: generation, i.e. how often the grain's ancestors split), and the
broken facets behind the plane coloured by mode (tension red, shear blue).

  tools/render/ldem_render.py grains_20000.pvtu -o fig.png
  tools/render/ldem_render.py grains_20000.pvtu --color cleavage_sn_tau_utilization:2
"""
import argparse
import os
import xml.etree.ElementTree as ET

import numpy as np


def _array(node):
    ncomp = int(node.get("NumberOfComponents", "1"))
    vals = np.array(node.text.split(), dtype=float) if node.text and node.text.strip() else np.zeros(0)
    return vals.reshape(-1, ncomp) if ncomp > 1 else vals


def read_piece(path):
    root = ET.parse(path).getroot()
    piece = root.find("UnstructuredGrid/Piece")
    pts = _array(piece.find("Points/DataArray")).reshape(-1, 3)
    cells = {a.get("Name"): _array(a) for a in piece.find("Cells").findall("DataArray")}
    data = {a.get("Name"): _array(a) for a in piece.find("CellData").findall("DataArray")}
    return pts, cells, data


def read_pvtu(path):
    """Polygons (list of (n, 3) arrays) per cell, the cell of each polygon, and cell data."""
    root = ET.parse(path).getroot()
    base = os.path.dirname(path)
    polys, owner, data, ncell = [], [], {}, 0
    for p in root.find("PUnstructuredGrid").findall("Piece"):
        pts, cells, d = read_piece(os.path.join(base, p.get("Source")))
        n = len(cells["offsets"])
        if "faces" in cells and len(cells["faces"]):
            f = cells["faces"].astype(int)
            start = 0
            for c, end in enumerate(cells["faceoffsets"].astype(int)):
                k = start + 1
                for _ in range(f[start]):
                    m = f[k]
                    polys.append(pts[f[k + 1:k + 1 + m]])
                    owner.append(ncell + c)
                    k += 1 + m
                start = end
        else:
            conn, start = cells["connectivity"].astype(int), 0
            for c, end in enumerate(cells["offsets"].astype(int)):
                polys.append(pts[conn[start:end]])
                owner.append(ncell + c)
                start = end
        for k, v in d.items():
            data.setdefault(k, []).append(v)
        ncell += n
    data = {k: np.concatenate(v) if v else np.zeros(0) for k, v in data.items()}
    return polys, np.array(owner, dtype=int), data, ncell


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("pvtu")
    ap.add_argument("-o", "--out", default=None)
    ap.add_argument("--cut", type=float, nargs=3, default=[0, 1, 0], help="cut-plane normal")
    ap.add_argument("--origin", type=float, nargs=3, default=None, help="(default: the centre)")
    ap.add_argument("--color", default="generation", help="cell field[:component]")
    ap.add_argument("--title", default=None)
    ap.add_argument("--alpha", type=float, default=0.12,
                    help="opacity of the grains that never split (cracks stay visible)")
    args = ap.parse_args()
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from mpl_toolkits.mplot3d.art3d import Poly3DCollection

    polys, owner, data, ncell = read_pvtu(args.pvtu)
    cen = np.zeros((ncell, 3))
    cnt = np.zeros(ncell)
    for P, c in zip(polys, owner):
        cen[c] += P.mean(0)
        cnt[c] += 1
    cen /= np.maximum(cnt, 1)[:, None]
    nrm = np.asarray(args.cut, float)
    nrm /= np.linalg.norm(nrm)
    org = np.asarray(args.origin, float) if args.origin else 0.5 * (cen.min(0) + cen.max(0))
    keep = (cen - org) @ nrm >= 0.0
    name, _, comp = args.color.partition(":")
    field = data.get(name)
    if field is None:
        field = np.zeros(ncell)
    if field.ndim > 1:
        field = field[:, int(comp or 0)]
    cmap = plt.get_cmap("viridis")
    gen_colors = {1: (0.95, 0.75, 0.1, 1.0), 2: (0.95, 0.45, 0.05, 1.0), 3: (0.55, 0.2, 0.6, 1.0)}
    fig = plt.figure(figsize=(4.5, 7))
    ax = fig.add_subplot(projection="3d")
    flo, fhi = np.percentile(field, [2, 98]) if len(field) else (0.0, 1.0)
    faces, colors = [], []
    for P, c in zip(polys, owner):
        if not keep[c]:
            continue
        # only the faces turned towards the viewer (in front of the plane)
        an = np.cross(P[1] - P[0], P[2] - P[0])
        if an @ nrm > 0:
            continue
        faces.append(P)
        if name == "generation":
            colors.append(gen_colors.get(int(field[c]), (0.7, 0.7, 0.7, args.alpha)))
        else:
            colors.append(cmap(np.clip((field[c] - flo) / (fhi - flo + 1e-300), 0, 1)))
    ax.add_collection3d(Poly3DCollection(faces, facecolors=colors, edgecolors=(0, 0, 0, 0.06),
                                         linewidths=0.2))
    crack_file = args.pvtu[:-5] + "_cracks.pvtu"
    ncr = 0
    if os.path.exists(crack_file):
        cp, co, cd, _ = read_pvtu(crack_file)
        cf, cc = [], []
        for P, c in zip(cp, co):
            if (P.mean(0) - org) @ nrm < 0:
                continue
            cf.append(P)
            cc.append((0.85, 0.1, 0.1, 0.9) if cd["mode"][c] == 1 else (0.1, 0.2, 0.85, 0.9))
        ncr = len(cf)
        if cf:
            ax.add_collection3d(Poly3DCollection(cf, facecolors=cc, edgecolors="none"))
    lo, hi = cen.min(0), cen.max(0)
    ext = np.maximum(hi - lo, 1e-12 + 0.05 * (hi - lo).max())
    ax.set_xlim(lo[0], hi[0])
    ax.set_ylim(lo[1], hi[1])
    ax.set_zlim(lo[2], hi[2])
    ax.set_box_aspect(tuple(ext / ext.max()), zoom=1.3)
    # look along the cut normal
    az = np.degrees(np.arctan2(-nrm[1], -nrm[0]))
    ax.view_init(elev=8, azim=az)
    ax.set_axis_off()
    ax.set_title(args.title or os.path.basename(args.pvtu), fontsize=9)
    if name == "generation":
        handles = [plt.Rectangle((0, 0), 1, 1, color=(0.7, 0.7, 0.7, 0.3))] + \
            [plt.Rectangle((0, 0), 1, 1, color=gen_colors[g]) for g in (1, 2, 3)] + \
            [plt.Rectangle((0, 0), 1, 1, color=(0.85, 0.1, 0.1)),
             plt.Rectangle((0, 0), 1, 1, color=(0.1, 0.2, 0.85))]
        ax.legend(handles, ["grain, never split", "split once", "twice", "three times",
                            "crack, tension", "crack, shear"], loc="lower center",
                  fontsize=6, ncol=3, frameon=False)
    fig.tight_layout()
    out = args.out or args.pvtu[:-5] + ".png"
    fig.savefig(out, dpi=150)
    print(f"{out}: {int(keep.sum())} grains behind the cut, {len(faces)} faces, {ncr} cracks")


if __name__ == "__main__":
    main()
