"""Element outlines on the sphere, rebuilt exactly as the C++ core places them.

Conventions (core/geom/quaternion.hpp, gnomonic.hpp, sphere.cpp):

- ``q_xyzw`` is Eigen's active rotation p (local -> global, ``global = p * local``), stored in
  Eigen's coefficient order x, y, z, w. The centroid's unit vector is ``p * z``.
- An element's vertices are stored in its own tangent plane z = R (gnomonic, centroid at the
  origin); the plane point (x, y) is the unit vector ``normalise(x, y, R)`` in local components
  (``gnomonic_inverse``).
- lon = atan2(u_y, u_x), lat = atan2(u_z, hypot(u_x, u_y)) (``lonlat_from_unit``; lon = 0 on the
  polar axis).

Every function takes arrays and works on the last axis, so one call handles all elements.
"""

import numpy as np


def rotate(q_xyzw, v):
    """p * v for unit quaternions p (..., 4) in x, y, z, w order and vectors v (..., 3).

    The same arithmetic as Eigen's ``_transformVector``: t = 2 u x v, v + w t + u x t.
    """
    u = q_xyzw[..., :3]
    w = q_xyzw[..., 3:4]
    t = np.cross(u, v)
    t = t + t
    return v + w * t + np.cross(u, t)


def centroid_unit(q_xyzw):
    """Centroid unit vectors (..., 3): the image of local +z."""
    z = np.zeros(q_xyzw.shape[:-1] + (3,))
    z[..., 2] = 1.0
    return rotate(q_xyzw, z)


def lonlat_from_unit(u):
    """(lon, lat) in degrees of (non-zero) vectors u (..., 3), as core/geom/sphere.cpp."""
    horizontal = np.hypot(u[..., 0], u[..., 1])
    lat = np.arctan2(u[..., 2], horizontal)
    lon = np.where(horizontal > 0.0, np.arctan2(u[..., 1], u[..., 0]), 0.0)
    return np.degrees(lon), np.degrees(lat)


def unit_from_lonlat(lon_deg, lat_deg):
    """Unit vectors (..., 3) of points given in degrees."""
    lon, lat = np.radians(lon_deg), np.radians(lat_deg)
    cl = np.cos(lat)
    return np.stack([cl * np.cos(lon), cl * np.sin(lon), np.sin(lat)], axis=-1)


def gnomonic_inverse(plane_m, radius_m):
    """Unit vectors (tangent-frame components) of plane points (..., 2) on z = R."""
    p = np.concatenate([plane_m, np.full(plane_m.shape[:-1] + (1,), radius_m)], axis=-1)
    return p / np.linalg.norm(p, axis=-1, keepdims=True)


def vertex_units(q_xyzw, vertices_local_m, element_of_vertex, radius_m):
    """Global unit vectors [V, 3] of every vertex: p_e * gnomonic_inverse(vertex).

    q_xyzw: [N, 4] attitudes of one frame; vertices_local_m: [V, 2]; element_of_vertex: [V].
    """
    local = gnomonic_inverse(vertices_local_m, radius_m)
    return rotate(q_xyzw[element_of_vertex], local)


def wrap_lon(lon_deg, centre_deg):
    """lon_deg moved by whole turns into [centre - 180, centre + 180).

    Applied per polygon with its centroid as the centre, so an element that straddles the
    antimeridian keeps its vertices together (some beyond +-180) instead of spanning the map.
    """
    return centre_deg + (lon_deg - centre_deg + 180.0) % 360.0 - 180.0


def east_north(centre_unit):
    """East and north unit vectors at a unit vector (as core/geom/sphere.cpp east_north_up:
    at a pole, east is +y)."""
    c = np.asarray(centre_unit, dtype=float)
    horizontal = np.hypot(c[0], c[1])
    if horizontal > 1e-15:
        east = np.array([-c[1] / horizontal, c[0] / horizontal, 0.0])
    else:
        east = np.array([0.0, 1.0, 0.0])
    north = np.cross(c, east)
    return east, north


class AzimuthalEqualArea:
    """Lambert azimuthal equal-area projection about a centre, x east and y north, in km.

    Equal area, so the plotted elements have their true areas (an element's own gnomonic area,
    the area the model uses, differs from its spherical area by O((size/R)^2)); element sides,
    great-circle arcs, bend by a negligible amount at the scale of one element.
    """

    def __init__(self, centre_unit, radius_m):
        c = np.asarray(centre_unit, dtype=float)
        self.centre = c / np.linalg.norm(c)
        self.east, self.north = east_north(self.centre)
        self.radius_m = float(radius_m)
        self.lon_deg, self.lat_deg = (float(a) for a in lonlat_from_unit(self.centre))

    def forward(self, u):
        """x, y (km) of unit vectors u (..., 3); the antipode maps to infinity."""
        cos_c = u @ self.centre
        with np.errstate(divide="ignore", invalid="ignore"):
            k = np.sqrt(2.0 / (1.0 + cos_c))
        scale = self.radius_m * 1e-3 * k
        return np.stack([scale * (u @ self.east), scale * (u @ self.north)], axis=-1)

    def __repr__(self):
        return (f"AzimuthalEqualArea(lon={self.lon_deg:.6g} deg, lat={self.lat_deg:.6g} deg, "
                f"R={self.radius_m:g} m)")


def polygon_area(xy, counts):
    """Signed shoelace areas of polygons packed in xy (..., Vmax, 2), each padded after its
    counts[e] vertices (counter-clockwise positive)."""
    vmax = xy.shape[-2]
    idx = np.arange(vmax)
    nxt = np.where(idx[None, :] + 1 < counts[:, None], idx[None, :] + 1, 0)
    valid = idx[None, :] < counts[:, None]
    x, y = xy[..., 0], xy[..., 1]
    xn = np.take_along_axis(x, np.broadcast_to(nxt, x.shape), axis=-1)
    yn = np.take_along_axis(y, np.broadcast_to(nxt, y.shape), axis=-1)
    cross = np.where(valid, x * yn - xn * y, 0.0)
    return 0.5 * cross.sum(axis=-1)
