#!/usr/bin/env python3
"""Benchmark: meshhaze's pass 2 against VTK's unstructured-grid volume mappers.

What is compared (issue 9): the same tetrahedral mesh, the same scalar
(E_magnitude), the same value window (2..60 mapped linearly to density /
opacity 0..1, clamped above), the same camera (meshhaze's default camera, read
from `--print-scene`: position, focal point, view up, vertical view angle), the
same image size and the same thread count, rendered in one run, alternating:

  1. meshhaze pass 2: a new `meshhaze` process with `--illumination ILL.bin`
     (the pass-1 result saved once at the start with `--save-illumination`).
     Its "pass 2 frame" is `timings.pass2 + timings.node_shadows` from the JSON
     report: pass 2 is the camera rays, which gather the in-scattered light from
     the saved pass-1 illumination (multiple scattering) and add direct single
     scattering of the sun from the per-node shadow depths (node_shadows: saved
     with the illumination since meshhaze 0.1 of 2026-12-15, so 0 then; older
     binaries retrace them for every view). Also
     printed: pass 2 alone and the whole process wall time (which adds loading
     the .vtk, building the point-location index and the empty-space skipping
     structure, and writing the PNG).
  2. vtkUnstructuredGridVolumeRayCastMapper (software ray caster, Bunyk
     traversal), one `renderWindow.Render()`.
  3. vtkOpenGLProjectedTetrahedraMapper (Shirley-Tuchman projected tetrahedra,
     cells sorted back to front on the CPU every frame, rasterised by Mesa's
     llvmpipe through OSMesa), one `renderWindow.Render()`.

Each VTK renderer is timed on `Render()` followed by `WaitForCompletion()`
(glFinish, so llvmpipe's deferred rasterisation is inside the time) after one
untimed warm-up frame (which pays the one-time set-up: the ray caster's face
tables and pre-integration table, the projected-tets mapper's colour mapping
and buffers). Every round moves the camera by 0.5 degree of azimuth about the
view-up axis through the focal point, for all three renderers alike, so that
no view-dependent result can be reused.

What differs: VTK renders emission-absorption only (grey emission, extinction
from the opacity transfer function; no scattering, no lights, no shadows).
meshhaze renders the sun-lit haze: extinction sigma + kappa_render,
in-scattering from the saved pass-1 illumination and direct single scattering
with a shadow ray per node. VTK's opacity is an attenuation coefficient per
ScalarOpacityUnitDistance (both mappers use 1 - exp(-opacity * length / unit
distance)); the unit distance is set to 1 / (sigma + kappa_render) so that
VTK's extinction equals meshhaze's. The images are therefore not expected to
be equal, only to show the same cloud from the same view.

Offscreen: VTK's PyPI wheel (vtk==9.7.2) picks its OpenGL window at run time;
with VTK_DEFAULT_OPENGL_WINDOW=vtkOSOpenGLRenderWindow (set here if unset) and
Debian's libosmesa6 installed it renders through OSMesa (llvmpipe). llvmpipe's
thread count is set to --threads through LP_NUM_THREADS (if unset); the ray
caster gets SetNumberOfThreads(--threads).

Dense mode (--dense, issue 37): the field fills the box. meshhaze gets no value
window (its default: the data range, logarithmic where the data span decades) and
--sigma 8 --kappa 2 --phase hg:0.6; VTK's opacity follows the same window (the
logarithmic curve by 65 points where meshhaze's is logarithmic). Besides the
steady frames it compares the whole meshhaze process with VTK's load and first
frame (reading the file and the ray caster's first Render()).
--meshhaze-args adds view options to the timed meshhaze runs (for example
"--adaptive 0.05"); the run that saves the illumination and VTK's transfer
functions do not see them. meshhaze's whole process starts from the saved
illumination (no pass 1); VTK's load and first frame read the file and render.

Usage (from the repository root):
    python3 tools/bench_vs_vtk.py --mesh target/bench-data/dipole_L.vtk \
        [--frames 5] [--threads 2] [--size 512] [--meshhaze target/release/meshhaze] \
        [--out-dir target/bench-data/bench_vs_vtk] [--zsweep] [--dense] [--meshhaze-args ARGS]

Prints the load average at start, every run's time, the medians and the
ratios VTK median / meshhaze median. Writes one PNG per renderer (round 1's
view) and meshhaze's reports into --out-dir.
"""

import argparse
import json
import math
import os
import statistics
import subprocess
import sys
import time
import tomllib

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
AZIMUTH_STEP_DEG = 0.5


def parse_args():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--mesh", required=True, help="tetrahedral mesh (.vtk legacy unstructured grid)")
    ap.add_argument("--frames", type=int, default=5, help="timed rounds (default 5)")
    ap.add_argument("--threads", type=int, default=2, help="threads for every renderer (default 2)")
    ap.add_argument("--size", default="512", help="image size N (NxN) or WxH (default 512)")
    ap.add_argument("--meshhaze", default=os.path.join(REPO, "target", "release", "meshhaze"),
                    help="meshhaze binary (default target/release/meshhaze)")
    ap.add_argument("--array", default="E_magnitude", help="point scalar (default E_magnitude)")
    ap.add_argument("--range", default="2,60", help="value window LO,HI (default 2,60)")
    ap.add_argument("--out-dir", default=os.path.join(REPO, "target", "bench-data", "bench_vs_vtk"),
                    help="illumination, reports and PNGs (default target/bench-data/bench_vs_vtk)")
    ap.add_argument("--dense", action="store_true",
                    help="the field fills the box: no value window, sigma 8, kappa 2, hg:0.6")
    ap.add_argument("--meshhaze-args", default="",
                    help="more options for the timed meshhaze runs, split at spaces: view "
                         "options only (the saved illumination and VTK's opacity do not see them)")
    ap.add_argument("--zsweep", action="store_true",
                    help="also time ONE frame of vtkUnstructuredGridVolumeZSweepMapper (slow; "
                         "first frame, no warm-up) after the rounds")
    return ap.parse_args()


def parse_size(s):
    if "x" in s:
        w, h = s.split("x")
        return int(w), int(h)
    return int(s), int(s)


def rotate_about(pos, focal, up, deg):
    """Rotate pos about the axis `up` through `focal` by deg (vtkCamera::Azimuth's sense)."""
    ux, uy, uz = up
    n = math.sqrt(ux * ux + uy * uy + uz * uz)
    ux, uy, uz = ux / n, uy / n, uz / n
    vx, vy, vz = (pos[0] - focal[0], pos[1] - focal[1], pos[2] - focal[2])
    a = math.radians(deg)
    c, s = math.cos(a), math.sin(a)
    dot = ux * vx + uy * vy + uz * vz
    cx, cy, cz = (uy * vz - uz * vy, uz * vx - ux * vz, ux * vy - uy * vx)
    r = (vx * c + cx * s + ux * dot * (1 - c),
         vy * c + cy * s + uy * dot * (1 - c),
         vz * c + cz * s + uz * dot * (1 - c))
    return (focal[0] + r[0], focal[1] + r[1], focal[2] + r[2])


def fmt_vec(v):
    return ",".join(repr(float(x)) for x in v)


def run(cmd):
    t0 = time.perf_counter()
    p = subprocess.run(cmd, capture_output=True, text=True)
    wall = time.perf_counter() - t0
    if p.returncode != 0:
        sys.exit(f"command failed ({p.returncode}): {' '.join(cmd)}\n{p.stdout}\n{p.stderr}")
    return wall, p


def main():
    args = parse_args()
    width, height = parse_size(args.size)
    threads = args.threads
    os.makedirs(args.out_dir, exist_ok=True)
    mesh = os.path.abspath(args.mesh)
    load_start = os.getloadavg()

    # Offscreen VTK through OSMesa; llvmpipe and VTK's SMP tools get --threads.
    os.environ.setdefault("VTK_DEFAULT_OPENGL_WINDOW", "vtkOSOpenGLRenderWindow")
    os.environ.setdefault("LP_NUM_THREADS", str(threads))
    import vtk  # noqa: E402  (after the environment is set)
    from vtk.util import numpy_support  # noqa: E402
    import numpy as np  # noqa: E402

    log = vtk.vtkStringOutputWindow()
    vtk.vtkOutputWindow.SetInstance(log)
    vtk.vtkSMPTools.Initialize(threads)

    mh = os.path.abspath(args.meshhaze)
    if args.dense:
        window = ["--sigma", "8", "--kappa", "2", "--phase", "hg:0.6"]
    else:
        window = ["--range", args.range]
    base = [mh, mesh, "--array", args.array, *window,
            "--size", f"{width}x{height}", "--threads", str(threads)]
    extra = args.meshhaze_args.split()

    print(f"load average at start (1, 5, 15 min): {load_start[0]:.2f} {load_start[1]:.2f} "
          f"{load_start[2]:.2f}  ({os.cpu_count()} cores)")
    print(f"mesh: {mesh}")
    print(f"meshhaze: {mh}")
    print(f"VTK {vtk.vtkVersion.GetVTKVersion()}, VTK_DEFAULT_OPENGL_WINDOW="
          f"{os.environ['VTK_DEFAULT_OPENGL_WINDOW']}, LP_NUM_THREADS={os.environ['LP_NUM_THREADS']}, "
          f"SMP backend {vtk.vtkSMPTools.GetBackend()}")
    print(f"size {width}x{height}, threads {threads}, rounds {args.frames}, "
          f"azimuth step {AZIMUTH_STEP_DEG} deg per round")

    # meshhaze's effective scene: camera and extinction.
    _, p = run(base + ["--print-scene"])
    scene = tomllib.loads(p.stdout)
    cam_pos = scene["camera_position"]
    focal = scene["focal_point"]
    up = scene["view_up"]
    view_angle = scene["view_angle"]
    extinction = scene["sigma"] + scene["kappa_render"]
    lo, hi = scene["range"]
    log_window = scene.get("log", False)
    print(f"meshhaze window {lo:.6g}..{hi:.6g}{' (logarithmic)' if log_window else ''}"
          f"{', more options for the timed runs: ' + ' '.join(extra) if extra else ''}")
    print(f"camera (meshhaze default): position {fmt_vec(cam_pos)}, focal point {fmt_vec(focal)}, "
          f"view up {fmt_vec(up)}, view angle {view_angle} deg")
    print(f"meshhaze sigma {scene['sigma']:.6g}, kappa_render {scene['kappa_render']:.6g} 1/m -> "
          f"VTK ScalarOpacityUnitDistance {1.0 / extinction:.6g} m")

    # Pass 1 once.
    ill = os.path.join(args.out_dir, "illumination.bin")
    rep0 = os.path.join(args.out_dir, "meshhaze_save.json")
    wall, _ = run(base + ["--save-illumination", ill, "--report", rep0, "-q",
                          "-o", os.path.join(args.out_dir, "meshhaze_full.png")])
    t0 = json.load(open(rep0))["timings"]
    print(f"meshhaze save-illumination run: {wall:.2f} s wall (pass1 {t0['pass1']:.2f} s, "
          f"pass2 {t0['pass2']:.2f} s, node_shadows {t0['node_shadows']:.2f} s)")

    # VTK: the mesh with float scalars.
    vtk_load_start = time.perf_counter()
    reader = vtk.vtkUnstructuredGridReader()
    reader.SetFileName(mesh)
    reader.ReadAllScalarsOn()
    reader.ReadAllFieldsOn()
    reader.Update()
    grid = reader.GetOutput()
    pd = grid.GetPointData()
    arr = pd.GetArray(args.array)
    if arr is None:
        sys.exit(f"no point array {args.array!r} in {mesh}")
    fl = numpy_support.numpy_to_vtk(numpy_support.vtk_to_numpy(arr).astype(np.float32), deep=1)
    fl.SetName(args.array)
    for k in reversed(range(pd.GetNumberOfArrays())):  # keep only the float scalars
        pd.RemoveArray(k)
    pd.SetScalars(fl)
    dct = grid.GetDistinctCellTypesArray()
    types = sorted(int(dct.GetValue(k)) for k in range(dct.GetNumberOfTuples()))
    if types != [vtk.VTK_TETRA]:
        tri = vtk.vtkDataSetTriangleFilter()
        tri.SetInputData(grid)
        tri.TetrahedraOnlyOn()
        tri.Update()
        grid = tri.GetOutput()
        print(f"VTK: cell types {types} -> vtkDataSetTriangleFilter")
    print(f"VTK: read {grid.GetNumberOfPoints()} points, {grid.GetNumberOfCells()} tets "
          f"in {time.perf_counter() - vtk_load_start:.2f} s; scalars {args.array} as float32")
    vtk_load = time.perf_counter() - vtk_load_start

    prop = vtk.vtkVolumeProperty()
    otf = vtk.vtkPiecewiseFunction()
    if log_window:
        for k in range(65):
            u = k / 64
            otf.AddPoint(lo * (hi / lo) ** u, u)
    else:
        otf.AddPoint(lo, 0.0)
        otf.AddPoint(hi, 1.0)
    otf.ClampingOn()
    ctf = vtk.vtkColorTransferFunction()
    ctf.AddRGBPoint(lo, 1.0, 1.0, 1.0)
    ctf.AddRGBPoint(hi, 1.0, 1.0, 1.0)
    prop.SetScalarOpacity(otf)
    prop.SetColor(ctf)
    prop.SetScalarOpacityUnitDistance(1.0 / extinction)
    prop.ShadeOff()
    prop.SetInterpolationTypeToLinear()

    def make_view(mapper):
        mapper.SetInputData(grid)
        vol = vtk.vtkVolume()
        vol.SetMapper(mapper)
        vol.SetProperty(prop)
        ren = vtk.vtkRenderer()
        ren.SetBackground(0, 0, 0)
        ren.AddVolume(vol)
        win = vtk.vtkRenderWindow()
        win.SetOffScreenRendering(1)
        win.SetSize(width, height)
        win.AddRenderer(ren)
        return win, ren

    def set_camera(ren, pos):
        cam = ren.GetActiveCamera()
        cam.SetFocalPoint(*focal)
        cam.SetPosition(*pos)
        cam.SetViewUp(*up)
        cam.SetViewAngle(view_angle)
        ren.ResetCameraClippingRange()

    def frame(win, ren, pos):
        set_camera(ren, pos)
        t = time.perf_counter()
        win.Render()
        win.WaitForCompletion()
        return time.perf_counter() - t

    def save_png(win, path):
        w2i = vtk.vtkWindowToImageFilter()
        w2i.SetInput(win)
        w2i.SetInputBufferTypeToRGB()
        w2i.ReadFrontBufferOff()
        w2i.Update()
        wr = vtk.vtkPNGWriter()
        wr.SetFileName(path)
        wr.SetInputConnection(w2i.GetOutputPort())
        wr.Write()

    rc = vtk.vtkUnstructuredGridVolumeRayCastMapper()
    rc.SetNumberOfThreads(threads)
    rc.AutoAdjustSampleDistancesOff()
    rc.SetImageSampleDistance(1.0)
    pt = vtk.vtkOpenGLProjectedTetrahedraMapper()
    views = {"raycast": make_view(rc), "ptets": make_view(pt)}
    print(f"VTK render window: {views['raycast'][0].GetClassName()}")
    first_frame = {}
    for name, (win, ren) in views.items():
        first_frame[name] = frame(win, ren, cam_pos)
        print(f"VTK {name} warm-up frame: {first_frame[name]:.2f} s")
    vtk_first = vtk_load + first_frame["raycast"]
    print(f"VTK ray caster, load and first frame: {vtk_first:.2f} s")
    gl = views["ptets"][0].ReportCapabilities().splitlines()
    print("OpenGL: " + "; ".join(x.strip() for x in gl[:3]))
    integ = rc.GetRayIntegrator()
    print(f"ray caster: integrator {integ.GetClassName() if integ else '(default, chosen by the mapper)'}, "
          f"threads {rc.GetNumberOfThreads()}, image sample distance {rc.GetImageSampleDistance()}")

    names = {"mh_p2": "meshhaze pass 2 + node shadows (report)",
             "mh_pass2": "meshhaze pass 2 alone (report)",
             "mh_wall": "meshhaze whole process (wall)",
             "raycast": "vtkUnstructuredGridVolumeRayCastMapper frame",
             "ptets": "vtkOpenGLProjectedTetrahedraMapper frame"}
    times = {k: [] for k in names}
    print()
    print("round  azimuth  mh p2+shadows  mh pass2  mh wall  VTK raycast  VTK ptets   (seconds)")
    for i in range(1, args.frames + 1):
        az = i * AZIMUTH_STEP_DEG
        pos = rotate_about(cam_pos, focal, up, az)
        rep = os.path.join(args.out_dir, f"meshhaze_round{i}.json")
        png = os.path.join(args.out_dir, f"meshhaze_round{i}.png")
        wall, _ = run(base + ["--illumination", ill, "--camera-position", fmt_vec(pos),
                              "--focal-point", fmt_vec(focal), "--view-up", fmt_vec(up),
                              "--view-angle", repr(float(view_angle)),
                              "--report", rep, "-o", png, "-q", *extra])
        tm = json.load(open(rep))["timings"]
        times["mh_p2"].append(tm["pass2"] + tm["node_shadows"])
        times["mh_pass2"].append(tm["pass2"])
        times["mh_wall"].append(wall)
        for name, (win, ren) in views.items():
            times[name].append(frame(win, ren, pos))
            if i == 1:
                save_png(win, os.path.join(args.out_dir, f"vtk_{name}_round1.png"))
        print(f"{i:5d}  {az:6.1f}   {times['mh_p2'][-1]:12.3f}  {times['mh_pass2'][-1]:8.3f}  "
              f"{times['mh_wall'][-1]:7.3f}  {times['raycast'][-1]:11.3f}  {times['ptets'][-1]:9.3f}",
              flush=True)

    med = {k: statistics.median(v) for k, v in times.items()}
    print()
    print("medians:")
    for k, label in names.items():
        print(f"  {label:48s} {med[k]:8.3f} s")
    print("ratios (VTK median / meshhaze median):")
    for vk in ("raycast", "ptets"):
        for mk in ("mh_p2", "mh_pass2", "mh_wall"):
            print(f"  {names[vk]:46s} / {names[mk]:40s} = {med[vk] / med[mk]:6.2f}")
    print(f"  VTK ray caster load and first frame {vtk_first:.3f} s / meshhaze whole process"
          f" = {vtk_first / med['mh_wall']:6.2f}")
    if args.dense:
        steady = med["raycast"] / med["mh_p2"]
        whole = vtk_first / med["mh_wall"]
        print(f"issue 37 target 1 (pass 2 >= 3x faster than VTK's steady ray-cast frame): "
              f"{'met' if steady >= 3.0 else 'NOT met'} ({steady:.2f}x); (the whole process >= 2x "
              f"faster than VTK's load and first frame): {'met' if whole >= 2.0 else 'NOT met'} "
              f"({whole:.2f}x)")
    else:
        ok = med["raycast"] / med["mh_p2"] >= 5.0
        print(f"issue 9 target (meshhaze pass 2 >= 5x faster than VTK's ray-cast frame): "
              f"{'met' if ok else 'NOT met'} ({med['raycast'] / med['mh_p2']:.2f}x)")

    if args.zsweep:
        zs = vtk.vtkUnstructuredGridVolumeZSweepMapper()
        zs.AutoAdjustSampleDistancesOff()
        zs.SetImageSampleDistance(1.0)
        win, ren = make_view(zs)
        pos = rotate_about(cam_pos, focal, up, AZIMUTH_STEP_DEG)
        z = frame(win, ren, pos)
        save_png(win, os.path.join(args.out_dir, "vtk_zsweep_round1.png"))
        print(f"vtkUnstructuredGridVolumeZSweepMapper: one frame (the first, no warm-up) {z:.2f} s; "
              f"ratio to meshhaze pass 2 + node shadows {z / med['mh_p2']:.2f}")

    load_end = os.getloadavg()
    print(f"load average at end: {load_end[0]:.2f} {load_end[1]:.2f} {load_end[2]:.2f}")
    msgs = log.GetOutput().strip()
    print("VTK messages: " + (("\n" + msgs) if msgs else "none"))
    print(f"images and reports: {args.out_dir}")


if __name__ == "__main__":
    main()
