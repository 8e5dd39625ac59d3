#!/usr/bin/env python3
"""Render a meshhaze scene with Mitsuba 3, as an independent check of meshhaze's images.

    python3 tools/render_mitsuba.py GRID.vol --scene scene.toml -o mitsuba.exr \
        [--spp N] [--variant llvm_ad_rgb|scalar_rgb] [--phase hg:G] [--seed S]

GRID.vol is the relative density rho in [0, 1] (meshhaze's transfer applied) in Mitsuba's
binary grid format, float32, one channel; scene.toml is what `meshhaze ... --print-scene`
writes. The output is linear radiance (grey, as RGB float32 EXR), like meshhaze's .exr.

Exact (up to Monte Carlo noise):
- the medium: sigma_t = (sigma + kappa) rho, constant albedo sigma / (sigma + kappa), as a
  `heterogeneous` medium inside a `cube` with a `null` BSDF that spans the file's bbox;
- sun -> `directional`, lamp without spot -> `point`, sky -> `constant`;
- the camera: `perspective`, vertical field of view (fov_axis = y, ParaView's convention),
  look_at, box pixel filter (meshhaze jitters uniformly inside the pixel);
- surfaces (.obj only): two-sided Lambertian, grey `reflectance` (0.8 if the scene has none);
- integrator `volpath`, unlimited depth (Russian roulette after Mitsuba's default depth).

Approximated (a warning is printed when it applies):
- phase: Mitsuba has `hg` and `isotropic`. hg:G and isotropic are exact; haze, rayleigh,
  schlick:K and schlick2:R,K,K2 become one HG lobe with the same mean cosine (each Schlick
  lobe's by numeric integration). `--phase hg:G` overrides the scene's phase.
- spot: meshhaze's I cos^n inside the cone becomes Mitsuba's spot, full intensity up to
  `beam_width`, then linear in angle down to 0 at `cutoff_angle`; the ramp is placed so the
  intensity halves at meshhaze's half-intensity angle (exact for n = 0: a hard cone).
- the grid: Mitsuba interpolates trilinearly between voxel centres (the file's bbox is the
  sample lattice grown by half a spacing; the medium's boundary cube is the lattice's box,
  where meshhaze's field ends); meshhaze interpolates linearly inside its tets.
- environment: Mitsuba's `constant` emitter both lights the scene and is what escaping
  camera rays see. meshhaze's `background` (camera rays) defaults to the sky radiance; when
  they differ, the sky radiance is used for both (or the background if there is no sky).
- kappa_render (pass 2's absorption) is ignored: the image is for kappa throughout.

Mitsuba's gridvolume ignores the bbox stored in the file (it puts the grid on [0, 1]^3
unless `to_world` is given or the undocumented `use_grid_bbox` is true), so this script
reads the bbox and builds `to_world` from it.
"""
import argparse
import math
import os
import struct
import sys
import time

import numpy as np

try:
    import tomllib
except ModuleNotFoundError:  # Python < 3.11
    import tomli as tomllib

DELTA_LIMIT = 1.0 - 1e-6  # meshhaze's clamp of |g| and |k|
MIXTURES = {"haze": [(0.9, 0.8), (0.1, -0.4)], "rayleigh": [(0.5, 0.5), (0.5, -0.5)]}


def warn(message):
    print(f"warning: {message}", file=sys.stderr)


def read_vol_bbox(path):
    """The bbox (min, max) and resolution of a one-channel float32 .vol file, after checking
    its header."""
    with open(path, "rb") as f:
        head = f.read(48)
    if len(head) < 48 or head[:3] != b"VOL" or head[3] != 3:
        sys.exit(f"{path}: not a version-3 Mitsuba .vol file")
    encoding, nx, ny, nz, channels = struct.unpack("<5i", head[4:24])
    if encoding != 1 or channels != 1:
        sys.exit(f"{path}: need encoding 1 (float32) and 1 channel, got {encoding}, {channels}")
    expected = 48 + 4 * nx * ny * nz
    if os.path.getsize(path) != expected:
        sys.exit(f"{path}: {os.path.getsize(path)} bytes, expected {expected} for {nx}x{ny}x{nz}")
    bbox = struct.unpack("<6f", head[24:48])
    lo, hi = np.array(bbox[:3]), np.array(bbox[3:])
    if not np.all(hi > lo):
        sys.exit(f"{path}: empty bbox {bbox}")
    return lo, hi, np.array([nx, ny, nz], float)


def schlick_mean_cosine(k):
    """Mean cosine of p_k(mu) = (1 - k^2) / (4 pi (1 - k mu)^2), by Gauss-Legendre in mu."""
    k = float(np.clip(k, -DELTA_LIMIT, DELTA_LIMIT))
    mu, weight = np.polynomial.legendre.leggauss(2000)
    p = (1.0 - k * k) / (4.0 * math.pi * (1.0 - k * mu) ** 2)
    return float(2.0 * math.pi * np.sum(weight * p * mu))


def phase_dict(text):
    """Mitsuba's phase function for meshhaze's phase string."""
    name, _, arg = text.partition(":")
    if name == "isotropic":
        return {"type": "isotropic"}
    if name == "hg":
        return {"type": "hg", "g": float(np.clip(float(arg), -DELTA_LIMIT, DELTA_LIMIT))}
    if name in MIXTURES:
        lobes = MIXTURES[name]
    elif name == "schlick":
        lobes = [(1.0, float(arg))]
    elif name == "schlick2":
        r, k, k2 = (float(x) for x in arg.split(","))
        lobes = [(r, k), (1.0 - r, k2)]
    else:
        sys.exit(f"phase '{text}': use isotropic, haze, rayleigh, hg:G, schlick:K or schlick2:R,K,K2")
    g = sum(w * schlick_mean_cosine(k) for w, k in lobes)
    warn(f"phase '{text}' approximated by HG with the same mean cosine g = {g:.6f}")
    return {"type": "hg", "g": g}


def spot_dict(mi, light, spot):
    """Mitsuba's spot for meshhaze's I cos^n(alpha) inside a cone of half-angle c."""
    axis = np.array(spot["axis"], float) / np.linalg.norm(spot["axis"])
    position = np.array(light["position"], float)
    up = [0, 0, 1] if abs(axis[2]) < 0.9 else [1, 0, 0]
    cutoff = min(float(spot["angle"]), 90.0)  # meshhaze emits nothing at mu <= 0
    n = float(spot["exponent"])
    beam = cutoff
    if n > 0:
        half = math.degrees(math.acos(0.5 ** (1.0 / n)))  # meshhaze's half-intensity angle
        if half < cutoff:
            beam = max(2.0 * half - cutoff, 0.0)
            cutoff = min(cutoff, 2.0 * half)
        shape = (f"a hard cone of {cutoff:.2f} deg" if beam == cutoff else
                 f"full to {beam:.2f} deg, linear to 0 at {cutoff:.2f} deg")
        warn(f"spot cos^{n:g} falloff approximated by {shape} (meshhaze: half intensity "
             f"at {half:.2f} deg, cut at {spot['angle']:g} deg)")
    return {
        "type": "spot",
        "intensity": float(light["intensity"]),
        "cutoff_angle": cutoff,
        "beam_width": beam,
        "to_world": mi.ScalarTransform4f().look_at(
            origin=position.tolist(), target=(position + axis).tolist(), up=up),
    }


def build_scene(mi, vol_path, scene, phase_text, spp):
    """The Mitsuba scene dictionary for a meshhaze scene."""
    lo, hi, res = read_vol_bbox(vol_path)
    unit_to_bbox = mi.ScalarTransform4f().translate(lo.tolist()).scale((hi - lo).tolist())
    # meshhaze's samples are lattice points: the field itself ends half a voxel inside the
    # file's box, so the medium's boundary is the lattice's box.
    half = 0.5 * (hi - lo) / res
    field_lo, field_hi = lo + half, hi - half
    unit_to_field = mi.ScalarTransform4f().translate(field_lo.tolist()).scale(
        (field_hi - field_lo).tolist())
    sigma, kappa = float(scene["sigma"]), float(scene["kappa"])
    if float(scene.get("kappa_render", kappa)) != kappa:
        warn(f"kappa_render = {scene['kappa_render']} ignored: the image is for kappa = {kappa}")
    extinction = sigma + kappa
    medium = {
        "type": "heterogeneous",
        "sigma_t": {"type": "gridvolume", "filename": os.path.abspath(vol_path),
                    "to_world": unit_to_bbox},
        "scale": extinction,
        "albedo": sigma / extinction if extinction > 0 else 0.0,
        "phase": phase_dict(phase_text),
    }
    width, height = (int(x) for x in scene["size"])
    camera = np.array(scene["camera_position"], float)
    sensor = {
        "type": "perspective",
        "fov_axis": "y",
        "fov": float(scene["view_angle"]),
        "to_world": mi.ScalarTransform4f().look_at(
            origin=camera.tolist(), target=scene["focal_point"], up=scene["view_up"]),
        "film": {"type": "hdrfilm", "width": width, "height": height,
                 "rfilter": {"type": "box"}, "pixel_format": "rgb"},
        "sampler": {"type": "independent", "sample_count": spp},
    }
    if np.all(camera > field_lo) and np.all(camera < field_hi):
        sensor["medium"] = {"type": "ref", "id": "haze"}
    d = {
        "type": "scene",
        "integrator": {"type": "volpath", "max_depth": -1},
        "sensor": sensor,
        "haze": medium,
        "haze_boundary": {
            "type": "cube",
            "to_world": unit_to_field @ mi.ScalarTransform4f().translate(0.5).scale(0.5),
            "bsdf": {"type": "null"},
            "interior": {"type": "ref", "id": "haze"},
        },
    }
    sky = 0.0
    for i, light in enumerate(scene.get("lights", [])):
        kind = light["kind"]
        if kind == "sun":
            d[f"light{i}"] = {"type": "directional", "direction": light["direction"],
                              "irradiance": float(light["irradiance"])}
        elif kind == "lamp" and light.get("spot") is None:
            d[f"light{i}"] = {"type": "point", "position": light["position"],
                              "intensity": float(light["intensity"])}
        elif kind == "lamp":
            d[f"light{i}"] = spot_dict(mi, light, light["spot"])
        elif kind == "sky":
            sky += float(light["radiance"])
        else:
            sys.exit(f"light kind '{kind}': use sun, lamp or sky")
    background = float(scene.get("background", sky))
    environment = sky if sky > 0 else background
    if background != sky:
        warn(f"background {background:g} differs from the sky radiance {sky:g}: Mitsuba's "
             f"environment ({environment:g}) both lights the scene and is seen by escaping rays")
    if environment > 0:
        d["environment"] = {"type": "constant", "radiance": environment}
    reflectance = scene.get("reflectance")
    if scene.get("surfaces") and reflectance is None:
        warn("no reflectance in the scene: surfaces are grey 0.8 (meshhaze uses their materials)")
    bsdf = {"type": "twosided",
            "bsdf": {"type": "diffuse", "reflectance": float(0.8 if reflectance is None else reflectance)}}
    for i, path in enumerate(scene.get("surfaces", [])):
        if not path.lower().endswith(".obj"):
            warn(f"surface {path} skipped: only .obj is supported")
            continue
        d[f"surface{i}"] = {"type": "obj", "filename": os.path.abspath(path), "bsdf": bsdf}
    return d, (width, height)


def set_variant(mi, variant):
    """Sets the variant, falling back to scalar_rgb if it is unavailable; returns the one set.

    Dr.Jit 1.5's LLVM backend emits llvm.minimum, which LLVM 15 and 16 cannot compile on
    x86 (the process aborts, uncatchably); 19 works. So an LLVM older than 17 means scalar.
    """
    if variant == "scalar_rgb":
        mi.set_variant(variant)
        return variant
    try:
        mi.set_variant(variant)
        import drjit as dr

        version = dr.detail.llvm_version()
        if version < (17,):
            raise RuntimeError(f"LLVM {'.'.join(map(str, version))} is too old (need >= 17)")
        return variant
    except (ImportError, AttributeError, RuntimeError) as error:
        warn(f"variant {variant} unavailable ({error}); using scalar_rgb. For the LLVM "
             "variant install libLLVM >= 17 (Debian 12: apt-get install libllvm19) or set "
             "DRJIT_LIBLLVM_PATH")
        mi.set_variant("scalar_rgb")
        return "scalar_rgb"


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("grid", help="relative density rho, Mitsuba .vol (float32, 1 channel)")
    parser.add_argument("--scene", required=True, help="TOML from meshhaze --print-scene")
    parser.add_argument("-o", "--output", required=True, help="output image (.exr)")
    parser.add_argument("--spp", type=int, default=64, help="samples per pixel (default 64)")
    parser.add_argument("--variant", default="llvm_ad_rgb", choices=["llvm_ad_rgb", "scalar_rgb"])
    parser.add_argument("--phase", help="override the scene's phase, e.g. hg:0.6")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()

    import mitsuba as mi

    variant = set_variant(mi, args.variant)
    with open(args.scene, "rb") as f:
        scene = tomllib.load(f)
    phase_text = args.phase or scene.get("phase", "haze")
    if args.phase and not args.phase.startswith("hg:"):
        sys.exit("--phase: give hg:G")
    d, (width, height) = build_scene(mi, args.grid, scene, phase_text, args.spp)
    start = time.perf_counter()
    loaded = mi.load_dict(d)
    image = np.array(mi.render(loaded, spp=args.spp, seed=args.seed), dtype=np.float32)
    seconds = time.perf_counter() - start
    mi.util.write_bitmap(args.output, image)
    paths = width * height * args.spp
    print(f"{args.output}: {width}x{height}, {args.spp} spp, {variant}, phase {phase_text}; "
          f"mean radiance {image[..., 0].mean():.6g}")
    print(f"{seconds:.2f} s wall clock (load + render), {paths / seconds:.4g} paths/s")


if __name__ == "__main__":
    main()
