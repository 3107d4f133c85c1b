"""The model's look: texture and colours read from the mesh file, and what each printed face shows.

A mesh file carries its look per *file* face: per-corner UVs into a texture image
(OBJ + MTL + image, GLB/glTF with an embedded image), vertex colours (PLY, OBJ, GLB)
or face colours. Fabrication does not print the file's faces: it scales the mesh,
merges coincident vertices (which would smear UV seams if UVs were kept per vertex)
and removes slivers (which merges, flips and drops faces). So the look is kept apart,
as the file has it (:class:`Look`), and mapped onto whatever faces are printed
(:func:`paint_faces`): each printed face takes the look of the file face nearest its
centroid, and its three corners are mapped into that face's UV chart (or colour
ramp) by the file face's own affine map, extrapolated where a corner lies a little
outside it. One chart per printed face keeps UV seams sharp and survives
simplification. Nothing here reads files except :func:`read_look`.
"""

from __future__ import annotations

import os
import re
from dataclasses import dataclass

import numpy as np

#: candidate file faces (nearest centroids) checked exactly for each printed face
CANDIDATES = 16


@dataclass(frozen=True, eq=False)
class Look:
    """The look of a mesh file, per file face.

    vertices : (v, 3) float64, file units (the file's own vertices, not merged)
    faces : (f, 3) int64, the file's faces in file order and winding
    uv : (f, 3, 2) float64 per-corner texture coordinates (v up), or None
    texture : (h, w, 3) uint8 RGB image, row 0 at the top (v = 1), or None
    corner_rgb : (f, 3, 3) float64 in [0, 1], per-corner colour (vertex colours, face colours
      repeated, or the material's colour), or None
    source : the file it came from
    warnings : one-line sentences for the user (a texture that could not be read, ...)
    """

    vertices: np.ndarray
    faces: np.ndarray
    uv: np.ndarray | None
    texture: np.ndarray | None
    corner_rgb: np.ndarray | None
    source: str
    warnings: tuple[str, ...] = ()

    @property
    def textured(self) -> bool:
        return self.uv is not None and self.texture is not None

    @property
    def printable(self) -> bool:
        """True when there is anything besides lines to print."""
        return self.textured or self.corner_rgb is not None


@dataclass(frozen=True, eq=False)
class FacePaint:
    """What each face of the printed (unfolded) mesh shows.

    uv : (f, 3, 2) float64 texture coordinates of each face's corners, in the printed mesh's
      vertex order (NaN for faces that are not textured)
    rgb : (f, 3, 3) float64 in [0, 1], per-corner colour of faces that are not textured
    textured : (f,) bool
    texture : (h, w, 3) uint8 RGB, row 0 at the top (v = 1), or None
    face_rgb : (f, 3) float64, each face's colour at its centroid (overviews, tab colour)
    origin : (f,) int64 the file face each printed face took its look from
    """

    uv: np.ndarray
    rgb: np.ndarray
    textured: np.ndarray
    texture: np.ndarray | None
    face_rgb: np.ndarray
    origin: np.ndarray

    @property
    def n_faces(self) -> int:
        return len(self.textured)


# ---------------------------------------------------------------- reading


def look_from_trimesh(loaded, path: str) -> Look | None:
    """The look of a mesh trimesh loaded with ``process=False`` (None when it has none).

    loaded : trimesh.Trimesh
    """
    from trimesh.visual.color import ColorVisuals
    from trimesh.visual.texture import TextureVisuals

    visual = loaded.visual
    vertices = np.asarray(loaded.vertices, dtype=np.float64)
    faces = np.asarray(loaded.faces, dtype=np.int64)
    warnings: list[str] = []
    uv = texture = corner = None
    if isinstance(visual, TextureVisuals):
        material = visual.material
        if visual.uv is not None and len(visual.uv) == len(vertices):
            image = _material_image(material)
            if image is not None:
                texture = _rgb_image(image)
                uv = np.asarray(visual.uv, dtype=np.float64)[faces]
            else:
                warnings.append(_missing_texture(path))
        colour = _material_colour(material)
        # a white (or default) material prints as the paper does: no look
        if texture is None and colour is not None and colour.min() < 0.999 and not warnings:
            corner = np.broadcast_to(colour, (len(faces), 3, 3)).copy()
    elif isinstance(visual, ColorVisuals) and visual.kind in ("vertex", "face"):
        if visual.kind == "vertex":
            vc = np.asarray(visual.vertex_colors, dtype=np.float64)[:, :3] / 255.0
            corner = vc[faces]
        else:
            fc = np.asarray(visual.face_colors, dtype=np.float64)[:, :3] / 255.0
            corner = np.repeat(fc[:, None, :], 3, axis=1)
    if uv is None and corner is None and not warnings:
        return None
    return Look(vertices, faces, uv, texture, corner, path, tuple(warnings))


def _rgb_image(image) -> np.ndarray:
    """(h, w, 3) uint8 RGB of a PIL image; transparency is printed over white paper."""
    if image.mode in ("RGBA", "LA", "P", "PA"):
        rgba = np.asarray(image.convert("RGBA"), dtype=np.float64)
        a = rgba[..., 3:4] / 255.0
        return np.round(rgba[..., :3] * a + 255.0 * (1.0 - a)).astype(np.uint8)
    return np.ascontiguousarray(np.asarray(image.convert("RGB"), dtype=np.uint8))


def _material_image(material):
    """The material's texture image (PIL): an MTL map_Kd or a glTF baseColorTexture, or None."""
    from trimesh.visual.material import PBRMaterial, SimpleMaterial

    if isinstance(material, SimpleMaterial):
        return material.image
    if isinstance(material, PBRMaterial):
        return material.baseColorTexture
    return None


def _material_colour(material) -> np.ndarray | None:
    """The material's flat colour (glTF baseColorFactor or MTL Kd) in [0, 1], or None."""
    from trimesh.visual.material import PBRMaterial, SimpleMaterial

    if isinstance(material, PBRMaterial):
        c = material.baseColorFactor
    elif isinstance(material, SimpleMaterial):
        c = material.diffuse
    else:
        return None
    if c is None:
        return None
    c = np.asarray(c, dtype=np.float64).reshape(-1)[:3]
    return c / 255.0 if c.max() > 1.0 else c


_MAP_KD = re.compile(r"^\s*map_Kd\s+(?:-\S+\s+\S+\s+)*(.+?)\s*$", re.MULTILINE)
_MTLLIB = re.compile(r"^\s*mtllib\s+(.+?)\s*$", re.MULTILINE)


def _missing_texture(path: str) -> str:
    """One line naming the texture an OBJ's MTL asks for and what is wrong with it."""
    folder = os.path.dirname(path)
    if path.lower().endswith(".obj"):
        try:
            with open(path, "r", encoding="utf-8", errors="replace") as fh:
                libs = _MTLLIB.findall(fh.read())
            for lib in libs:
                mtl = os.path.join(folder, lib)
                if not os.path.isfile(mtl):
                    return f"{path}: material file {lib} is missing; printing lines only"
                with open(mtl, "r", encoding="utf-8", errors="replace") as fh:
                    for name in _MAP_KD.findall(fh.read()):
                        img = os.path.join(folder, name)
                        what = "is missing" if not os.path.isfile(img) else "cannot be read as an image"
                        return f"{path}: texture {name} (from {lib}) {what}; printing lines only"
        except OSError as exc:
            return f"{path}: texture could not be read ({exc.strerror}); printing lines only"
    return f"{path}: the texture image is missing or cannot be read; printing lines only"


# ---------------------------------------------------------------- mapping onto printed faces


def paint_faces(look: Look, vertices: np.ndarray, faces: np.ndarray, factor: float) -> FacePaint | None:
    """Map the file's look onto the printed mesh.

    Parameters
    ----------
    look : the file's look (file units)
    vertices : (v, 3) float64, the printed mesh's vertices, in mm
    faces : (f, 3) int64, the printed mesh's faces
    factor : mm per file unit (the printed mesh is the file's mesh scaled by it, then cleaned)

    Returns None when the look has nothing to print.
    """
    if not look.printable:
        return None
    vertices = np.asarray(vertices, dtype=np.float64)
    faces = np.asarray(faces, dtype=np.int64)
    src = look.vertices[look.faces] * float(factor)                 # (g, 3, 3) mm
    tri = vertices[faces]                                           # (f, 3, 3) mm
    origin = _nearest_faces(src, tri.mean(axis=1))
    bary = _barycentric(src[origin], tri)                           # (f, 3, 3) corner weights
    n = len(faces)
    textured = np.zeros(n, dtype=bool)
    uv = np.full((n, 3, 2), np.nan)
    rgb = np.ones((n, 3, 3))
    texture, file_uv = look.texture, look.uv
    if texture is not None and file_uv is not None:
        textured[:] = True
        uv = np.einsum("fkj,fjc->fkc", bary, file_uv[origin])
    else:
        texture = None
    if look.corner_rgb is not None:
        rgb = np.clip(np.einsum("fkj,fjc->fkc", bary, look.corner_rgb[origin]), 0.0, 1.0)
    face_rgb = sample_texture(texture, uv.mean(axis=1)) / 255.0 if texture is not None else rgb.mean(axis=1)
    return FacePaint(uv, rgb, textured, texture, face_rgb, origin)


def _nearest_faces(src: np.ndarray, points: np.ndarray) -> np.ndarray:
    """(p,) int64: for each point (p, 3) the triangle of src (g, 3, 3) closest to it.

    A k-d tree on the triangles' centroids gives candidates; the exact point-triangle
    distance decides (a point inside a large face can be nearer a small face's centroid).
    """
    from scipy.spatial import cKDTree

    k = min(CANDIDATES, len(src))
    _, cand = cKDTree(src.mean(axis=1)).query(points, k=k)
    cand = np.asarray(cand, dtype=np.int64).reshape(len(points), k)
    d = _point_triangle_distance(np.repeat(points, k, axis=0), src[cand.reshape(-1)]).reshape(-1, k)
    return cand[np.arange(len(points)), np.argmin(d, axis=1)]


def _point_triangle_distance(p: np.ndarray, tri: np.ndarray) -> np.ndarray:
    """(m,) distance from points p (m, 3) to triangles tri (m, 3, 3): the plane inside, else the sides."""
    a, b, c = tri[:, 0], tri[:, 1], tri[:, 2]
    n = np.cross(b - a, c - a)
    nn = np.einsum("ij,ij->i", n, n)
    safe = np.where(nn > 0, nn, 1.0)
    q = p - (np.einsum("ij,ij->i", p - a, n) / safe)[:, None] * n     # projected onto the plane
    inside = nn > 0
    for u, v in ((a, b), (b, c), (c, a)):
        inside &= np.einsum("ij,ij->i", np.cross(v - u, q - u), n) >= 0
    plane = np.abs(np.einsum("ij,ij->i", p - a, n)) / np.sqrt(safe)
    best = np.full(len(p), np.inf)
    for u, v in ((a, b), (b, c), (c, a)):
        e = v - u
        ee = np.einsum("ij,ij->i", e, e)
        t = np.clip(np.einsum("ij,ij->i", p - u, e) / np.where(ee > 0, ee, 1.0), 0.0, 1.0)
        best = np.minimum(best, np.linalg.norm(p - (u + t[:, None] * e), axis=1))
    return np.where(inside, plane, best)


def _barycentric(src: np.ndarray, tri: np.ndarray) -> np.ndarray:
    """(f, 3, 3): weights of each corner of tri (f, 3, 3) in the plane of src (f, 3, 3).

    Row k holds the weights of corner k on src's three corners (they sum to 1; outside
    the source face some are negative: the affine map extrapolated). A degenerate source
    face gives every corner its centroid's weights.
    """
    a = src[:, 0]
    e1, e2 = src[:, 1] - a, src[:, 2] - a
    g11 = np.einsum("ij,ij->i", e1, e1)
    g12 = np.einsum("ij,ij->i", e1, e2)
    g22 = np.einsum("ij,ij->i", e2, e2)
    det = g11 * g22 - g12 * g12
    ok = det > 1e-12 * np.maximum(g11 * g22, 1e-300)
    safe = np.where(ok, det, 1.0)
    d = tri - a[:, None, :]                                          # (f, 3, 3)
    r1 = np.einsum("fkj,fj->fk", d, e1)
    r2 = np.einsum("fkj,fj->fk", d, e2)
    w1 = (g22[:, None] * r1 - g12[:, None] * r2) / safe[:, None]
    w2 = (g11[:, None] * r2 - g12[:, None] * r1) / safe[:, None]
    out = np.stack([1.0 - w1 - w2, w1, w2], axis=2)
    out[~ok] = 1.0 / 3.0
    return out


def sample_texture(texture: np.ndarray, uv: np.ndarray) -> np.ndarray:
    """(n, 3) float64 in 0..255: `texture` (h, w, 3) uint8 at uv (n, 2), bilinear, repeating.

    v = 0 is the image's bottom row (the OBJ and trimesh convention).
    """
    h, w = texture.shape[:2]
    x = np.mod(uv[:, 0], 1.0) * w - 0.5
    y = (1.0 - np.mod(uv[:, 1], 1.0)) * h - 0.5
    x0 = np.floor(x)
    y0 = np.floor(y)
    fx = (x - x0)[:, None]
    fy = (y - y0)[:, None]
    x0 = x0.astype(np.int64)
    y0 = y0.astype(np.int64)
    xa, xb = np.mod(x0, w), np.mod(x0 + 1, w)
    ya, yb = np.clip(y0, 0, h - 1), np.clip(y0 + 1, 0, h - 1)
    t = texture
    top = t[ya, xa] * (1.0 - fx) + t[ya, xb] * fx
    bottom = t[yb, xa] * (1.0 - fx) + t[yb, xb] * fx
    return top * (1.0 - fy) + bottom * fy


__all__ = ["FacePaint", "Look", "look_from_trimesh", "paint_faces", "sample_texture"]
