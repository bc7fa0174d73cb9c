"""Slow, obviously correct all-pairs twins of the fast numba passes (stumpy's tests/naive.py
idea): every fast pass is compared with these on small random inputs."""
from __future__ import annotations

import numpy as np

from sph_ros.core.kernels import kernel_dw_array, kernel_w_array  # noqa: F401 (re-exported)


def neighbour_sets(pos, radius):
    """{i: set of j != i with |x_i - x_j| < radius} by brute force."""
    d = np.linalg.norm(pos[:, None, :] - pos[None, :, :], axis=2)
    return {i: set(np.flatnonzero((d[i] < radius) & (np.arange(len(pos)) != i))) for i in range(len(pos))}


def mirror_images(pos, vel, W, H, R, vW=0.0, vH=0.0):
    """Images of every particle within R of a wall: across each near wall, and across both at a
    corner. Returns (image positions, image velocities, source index)."""
    P, V, S = [], [], []
    for i, ((x, y), (vx, vy)) in enumerate(zip(pos, vel)):
        xr = [(-x, -vx)] if x < R else ([(2 * W - x, 2 * vW - vx)] if W - x < R else [])
        yr = [(-y, -vy)] if y < R else ([(2 * H - y, 2 * vH - vy)] if H - y < R else [])
        for (ix, ivx) in xr:
            P.append((ix, y)); V.append((ivx, vy)); S.append(i)
        for (iy, ivy) in yr:
            P.append((x, iy)); V.append((vx, ivy)); S.append(i)
        for (ix, ivx) in xr:
            for (iy, ivy) in yr:
                P.append((ix, iy)); V.append((ivx, ivy)); S.append(i)
    return np.array(P).reshape(-1, 2), np.array(V).reshape(-1, 2), np.array(S, dtype=int)


def density(pos, images, mass, kid, R, lattice):
    """rho_i = m (sum over fluid incl. self + sum over images) W / S."""
    allp = np.vstack([pos, images])
    r = np.linalg.norm(pos[:, None, :] - allp[None, :, :], axis=2)
    return mass * kernel_w_array(kid, r, R).sum(axis=1) / lattice


def pressure_acceleration(pos, rho, p, images, img_rho, img_p, mass, kid, R,
                          vel=None, img_vel=None, h=1.0, alpha=0.0, c0=0.0, nu=0.0):
    """a_i = -sum_j m (p_i/rho_i^2 + p_j/rho_j^2 + Pi_ij) dW/dr r_ij/|r_ij| over fluid and
    images, Pi_ij = -alpha c0 h (v_ij.r_ij)/(r^2 + 0.01 h^2) / rho_avg for approaching pairs
    (alpha: one value, or one per fluid particle and image, alpha_ij their mean),
    plus the laminar term sum_j m/rho_avg 8 nu (v_ij.r_ij)/(r^2 + 0.01 h^2) dW/dr r_ij/|r_ij|."""
    allp = np.vstack([pos, images])
    allrho = np.concatenate([rho, img_rho])
    allpr = np.concatenate([p, img_p])
    allv = None if vel is None else np.vstack([vel, img_vel])
    acc = np.zeros_like(pos)
    for i in range(len(pos)):
        d = pos[i] - allp
        r = np.linalg.norm(d, axis=1)
        m = r > 0
        term = p[i] / rho[i] ** 2 + allpr[m] / allrho[m] ** 2
        a_ij = alpha if np.ndim(alpha) == 0 else 0.5 * (alpha[i] + np.asarray(alpha)[m])
        if np.any(np.asarray(alpha) > 0):
            vr = np.einsum("ij,ij->i", vel[i] - allv[m], d[m])
            pi = -a_ij * c0 * h * vr / (r[m] ** 2 + 0.01 * h * h) / (0.5 * (rho[i] + allrho[m]))
            term = term + np.where(vr < 0, pi, 0.0)
        coef = -mass * term * kernel_dw_array(kid, r[m], R) / r[m]
        if nu > 0:
            vr = np.einsum("ij,ij->i", vel[i] - allv[m], d[m])
            coef = coef + (mass / (0.5 * (rho[i] + allrho[m])) * 8 * nu * vr
                           / (r[m] ** 2 + 0.01 * h * h) * kernel_dw_array(kid, r[m], R) / r[m])
        acc[i] = (coef[:, None] * d[m]).sum(axis=0)
    return acc


def velocity_divergence(pos, vel, rho, images, img_vel, mass, kid, R):
    """div v_i = (1/rho_i) sum_j m (v_j - v_i) . grad W_ij over fluid and images."""
    allp = np.vstack([pos, images])
    allv = np.vstack([vel, img_vel])
    out = np.empty(len(pos))
    for i in range(len(pos)):
        d = pos[i] - allp
        r = np.linalg.norm(d, axis=1)
        m = r > 0
        vr = np.einsum("ij,ij->i", allv[m] - vel[i], d[m])
        out[i] = mass * np.sum(vr * kernel_dw_array(kid, r[m], R) / r[m]) / rho[i]
    return out


def continuity_rate(pos, vel, rho, images, img_vel, img_rho, mass, kid, R, diffusion, rho0_c2,
                    b):
    """d rho_i / dt = rho_i sum_j V_j (v_i - v_j) . grad W_ij + diffusion sum_j V_j psi_ij .
    grad W_ij, psi_ij = 2 (rho_j - rho_i - rho0 b . (x_j - x_i) / c0^2) (x_j - x_i) / r^2,
    over fluid and images (V_j = m / rho_j, b a constant body acceleration)."""
    allp, allv = np.vstack([pos, images]), np.vstack([vel, img_vel])
    allrho = np.concatenate([rho, img_rho])
    out = np.zeros(len(pos))
    for i in range(len(pos)):
        d = pos[i] - allp
        r = np.linalg.norm(d, axis=1)
        m = r > 0
        gradW = kernel_dw_array(kid, r[m], R)[:, None] * d[m] / r[m][:, None]
        V = mass / allrho[m]
        cont = rho[i] * np.sum(V * np.einsum("ij,ij->i", vel[i] - allv[m], gradW))
        rD = allrho[m] - rho[i] - rho0_c2 * (-d[m]) @ np.asarray(b)
        psi = 2.0 * rD[:, None] * (-d[m]) / (r[m] ** 2)[:, None]
        out[i] = cont + diffusion * np.sum(V * np.einsum("ij,ij->i", psi, gradW))
    return out


# ---- rigid bodies: the liquid's pairs with boundary particles (body_coupling.py) -------------
def rigid_points(local, owner, poses, twists):
    """Boundary particles at their bodies' poses (x, y, angle) and twists (vx, vy, omega):
    positions and velocities, one body at a time."""
    pos = np.empty_like(local)
    vel = np.empty_like(local)
    for r, ((lx, ly), k) in enumerate(zip(local, owner)):
        x, y, a = poses[k]
        d = np.array([np.cos(a) * lx - np.sin(a) * ly, np.sin(a) * lx + np.cos(a) * ly])
        pos[r] = (x, y) + d
        vx, vy, w = twists[k]
        vel[r] = (vx - w * d[1], vy + w * d[0])
    return pos, vel


def body_reaction(pos, vel, rho, p, bpos, bvel, brho, bp, owner, centres, mass, kid, R,
                  h=1.0, alpha=0.0, balpha=0.0, c0=0.0, nu=0.0):
    """(F_x, F_y, torque about the centre) on each body: minus the pair forces of
    naive.pressure_acceleration between every liquid particle and every boundary particle.
    alpha: the liquid's (one value or one per particle), balpha the boundary particles'."""
    out = np.zeros((len(centres), 3))
    alpha = np.broadcast_to(np.asarray(alpha, float), (len(pos),))
    for i in range(len(pos)):
        d = pos[i] - bpos
        r = np.linalg.norm(d, axis=1)
        near = (r < R) & (r > 0)
        for b in np.flatnonzero(near):
            term = p[i] / rho[i] ** 2 + bp[b] / brho[b] ** 2
            vr = (vel[i] - bvel[b]) @ d[b]
            inv = 1.0 / ((r[b] ** 2 + 0.01 * h * h) * (rho[i] + brho[b]))
            if vr < 0:
                term -= (alpha[i] + balpha) * c0 * h * vr * inv
            coef = -mass * term + 16.0 * nu * mass * vr * inv
            f = mass * coef * kernel_dw_array(kid, r[b], R) / r[b] * d[b]   # on particle i
            k = owner[b]
            out[k, :2] -= f
            c = centres[k]
            out[k, 2] -= (pos[i, 0] - c[0]) * f[1] - (pos[i, 1] - c[1]) * f[0]
    return out


def boundary_pressure(pos, rho, p, bpos, kid, R, g=(0.0, -9.81), baccel=None, clamp=True):
    """p_b = (sum_f p_f W_bf + sum_f rho_f (g - a_b) . (x_b - x_f) W_bf) / sum_f W_bf over all
    liquid particles (Adami et al. 2012, eq. 27); 0 where no liquid particle is in reach."""
    out = np.zeros(len(bpos))
    for b in range(len(bpos)):
        d = bpos[b] - pos
        w = kernel_w_array(kid, np.linalg.norm(d, axis=1), R)
        if w.sum() <= 0:
            continue
        gb = np.asarray(g, float) - (0.0 if baccel is None else baccel[b])
        v = (np.sum(p * w) + np.sum(rho * (d @ gb) * w)) / w.sum()
        out[b] = max(v, 0.0) if clamp else v
    return out


def stiffness_impulse(pos, dq, bpos, owner, centres, mass, kid, R, dt):
    """Each body's impulse (J_x, J_y, L about its centre) of a stiffness field dq pushed for dt
    through the pairs with stiffness 0 on the body's side: m dt m dq_i grad W_ib."""
    out = np.zeros((len(centres), 3))
    for i in range(len(pos)):
        d = pos[i] - bpos
        r = np.linalg.norm(d, axis=1)
        for b in np.flatnonzero((r < R) & (r > 0)):
            j = mass * mass * dt * dq[i] * kernel_dw_array(kid, r[b], R) / r[b] * d[b]
            k = owner[b]
            c = centres[k]
            out[k] += (j[0], j[1], (pos[i, 0] - c[0]) * j[1] - (pos[i, 1] - c[1]) * j[0])
    return out
