#!/usr/bin/env python3
"""The viewer's page in a real browser (Debian's chromium through chromedriver, Selenium).

Starts `meshhaze view` on a free loopback port, opens its page headless and checks that:
  - the page loads, pass 1's progress ends, and the image shows the haze (many distinct
    colours, a spread of brightness, the page's frame counter moving);
  - a drag orbits: the camera changes and a new full frame differs from the first;
  - shift-drag pans (the focal point moves), the wheel zooms (the distance changes), the
    +Z button looks along +Z;
  - the downloads link to the routes and the scene link parses as TOML;
  - a relight (sigma) runs a new pass 1 and shows a different frame;
  - Ctrl-C (SIGINT) ends the viewer with exit status 0.
With --latency N it also drags N times and prints the median latency from a move to its
first preview frame and to its full frame, as the page measured them.

Usage: viewer_browser_test.py [--meshhaze BIN] [--latency N] FIELD [SURFACES...] [-- FLAGS...]
Needs: selenium (pip), chromium and chromium-driver (Debian packages).
"""

import argparse
import json
import re
import signal
import statistics
import subprocess
import sys
import threading
import time
import tomllib
import urllib.request

from selenium import webdriver
from selenium.webdriver.chrome.service import Service
from selenium.webdriver.common.action_chains import ActionChains
from selenium.webdriver.common.actions.wheel_input import ScrollOrigin
from selenium.webdriver.common.by import By
from selenium.webdriver.common.keys import Keys


def fail(message):
    print(f"viewer_browser_test: FAILED: {message}", file=sys.stderr)
    sys.exit(1)


def check(condition, message):
    if not condition:
        fail(message)
    print(f"ok: {message}")


def start_viewer(binary, inputs, flags):
    command = [binary, "view", *inputs, "--no-browser", "--port", "0", "-q", *flags]
    viewer = subprocess.Popen(command, stderr=subprocess.PIPE, text=True)
    for line in viewer.stderr:
        sys.stderr.write(line)
        found = re.search(r"http://[0-9.]+:\d+/", line)
        if found:
            # The rest of stderr is copied on, so that the pipe never fills.
            threading.Thread(target=lambda: [sys.stderr.write(l) for l in viewer.stderr],
                             daemon=True).start()
            return viewer, found.group(0)
    fail(f"no URL from {' '.join(command)} (exit {viewer.poll()})")


def browser():
    options = webdriver.ChromeOptions()
    options.binary_location = "/usr/bin/chromium"
    for flag in ["--headless=new", "--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage",
                 "--window-size=1280,900"]:
        options.add_argument(flag)
    return webdriver.Chrome(service=Service("/usr/bin/chromedriver"), options=options)


def state(driver):
    return driver.execute_script("return JSON.parse(JSON.stringify(window.meshhaze || {}));")


def wait_for(driver, predicate, what, timeout=300):
    deadline = time.time() + timeout
    while time.time() < deadline:
        s = state(driver)
        if predicate(s):
            return s
        time.sleep(0.05)
    fail(f"timed out waiting for {what}: {json.dumps(state(driver))[:400]}")


def full_frame_after(frames):
    """A predicate: a full (or refined) frame shown after `frames` frames."""
    return lambda s: s.get("frames", 0) > frames and (s.get("last") or {}).get("kind") in ("full", "refined")


# The shown image's pixels through a canvas: [distinct colours, brightness spread, bytes].
PIXELS = """
const img = document.getElementById('frame');
const c = document.createElement('canvas');
c.width = img.naturalWidth; c.height = img.naturalHeight;
const g = c.getContext('2d'); g.drawImage(img, 0, 0);
const d = g.getImageData(0, 0, c.width, c.height).data;
const colours = new Set(); let sum = 0, sum2 = 0, n = 0;
for (let i = 0; i < d.length; i += 4) {
  colours.add((d[i] << 16) | (d[i + 1] << 8) | d[i + 2]);
  const y = 0.2126 * d[i] + 0.7152 * d[i + 1] + 0.0722 * d[i + 2];
  sum += y; sum2 += y * y; n += 1;
}
let hash = 0; for (let i = 0; i < d.length; i += 1) hash = (hash * 31 + d[i]) >>> 0;
return [colours.size, Math.sqrt(Math.max(0, sum2 / n - (sum / n) ** 2)), hash, c.width, c.height];
"""


def drag(driver, element, dx, dy, shift=False):
    actions = ActionChains(driver)
    if shift:
        actions.key_down(Keys.SHIFT)
    actions.move_to_element(element).click_and_hold()
    for _ in range(4):
        actions.move_by_offset(dx // 4, dy // 4)
    actions.release()
    if shift:
        actions.key_up(Keys.SHIFT)
    actions.perform()


def distance(camera):
    return sum((a - b) ** 2 for a, b in zip(camera["camera_position"], camera["focal_point"])) ** 0.5


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--meshhaze", default="target/debug/meshhaze")
    parser.add_argument("--latency", type=int, default=0, help="drags whose latency to measure")
    parser.add_argument("inputs", nargs="+", help="FIELD [SURFACES...], then -- and flags")
    args, flags = parser.parse_known_args()
    flags = [f for f in flags if f != "--"]
    viewer, url = start_viewer(args.meshhaze, args.inputs, flags)
    driver = None
    try:
        driver = browser()
        driver.get(url)
        check("meshhaze" in driver.title, f"the page loads ({driver.title})")
        s = wait_for(driver, full_frame_after(0), "the first full frame")
        colours, spread, first_hash, width, height = driver.execute_script(PIXELS)
        check(width == s["last"]["width"] and height == s["last"]["height"],
              f"the image is {width}x{height}")
        check(colours > 50 and spread > 3.0,
              f"the image shows the haze ({colours} colours, brightness spread {spread:.1f})")
        served = s["served"]
        image = driver.find_element(By.ID, "frame")

        frames = s["frames"]
        drag(driver, image, 0, 40)
        s = wait_for(driver, full_frame_after(frames), "a full frame after a drag")
        moved = s["last"]["camera"]
        check(moved["camera_position"] != served["camera_position"], "a drag moves the camera")
        check(abs(distance(moved) - distance(served)) < 1e-6 * distance(served),
              "an orbit keeps the distance to the focal point")
        # The served view-up made perpendicular to the view direction, as the page does.
        forward = [f - p for p, f in zip(served["camera_position"], served["focal_point"])]
        n = sum(x * x for x in forward) ** 0.5
        forward = [x / n for x in forward]
        along = sum(u * f for u, f in zip(served["view_up"], forward))
        up = [u - along * f for u, f in zip(served["view_up"], forward)]
        height = lambda c: sum((p - f) * u for p, f, u in zip(c["camera_position"], c["focal_point"], up))
        check(height(moved) > height(served), "a drag down raises the camera (as VTK's trackball)")
        after_drag = driver.execute_script(PIXELS)[2]
        check(after_drag != first_hash, "the new view's frame differs from the first")
        check("preview" in s["timings"] and "full" in s["timings"],
              f"a preview then a full frame ({s['timings']})")

        frames = s["frames"]
        drag(driver, image, 40, 0, shift=True)
        s = wait_for(driver, full_frame_after(frames), "a full frame after a shift-drag")
        panned = s["last"]["camera"]
        check(panned["focal_point"] != moved["focal_point"]
              and abs(distance(panned) - distance(moved)) < 1e-6 * distance(moved),
              "shift-drag pans: the focal point moves with the camera")

        frames = s["frames"]
        before = distance(s["last"]["camera"])
        ActionChains(driver).scroll_from_origin(ScrollOrigin.from_element(image), 0, 200).perform()
        s = wait_for(driver, lambda t: full_frame_after(frames)(t)
                     and abs(distance(t["last"]["camera"]) - before) > 1e-6 * before, "a zoom")
        check(distance(s["last"]["camera"]) > before, "the wheel zooms out")

        frames = s["frames"]
        driver.find_element(By.CSS_SELECTOR, '[data-axis="+z"]').click()
        s = wait_for(driver, full_frame_after(frames), "the +Z view")
        c = s["last"]["camera"]
        offset = [p - f for p, f in zip(c["camera_position"], c["focal_point"])]
        check(abs(offset[0]) < 1e-9 and abs(offset[1]) < 1e-9 and offset[2] < 0,
              "+Z looks along +Z, from below")

        scene_link = driver.find_element(By.ID, "get-scene").get_attribute("href")
        scene = tomllib.loads(urllib.request.urlopen(scene_link).read().decode())
        check(scene["camera_position"] == c["camera_position"], "the scene download has the view")
        for link in ["get-png", "get-exr", "get-camera", "get-legend"]:
            href = driver.find_element(By.ID, link).get_attribute("href")
            with urllib.request.urlopen(href) as response:
                check(response.status == 200 and len(response.read()) > 0, f"{link} downloads")

        if args.latency:
            previews, fulls = [], []
            driver.find_element(By.ID, "reset").click()
            for i in range(args.latency):
                s = wait_for(driver, lambda t: (t.get("last") or {}).get("kind") == "refined"
                             or t.get("timings", {}).get("full") is not None, "a settled view")
                frames = s["frames"]
                drag(driver, image, 30 if i % 2 == 0 else -30, 0)
                s = wait_for(driver, full_frame_after(frames), "a full frame")
                previews.append(s["timings"].get("preview", float("nan")))
                fulls.append(s["timings"]["full"])
            print(f"latency over {args.latency} drags: first preview median {statistics.median(previews)} ms "
                  f"(max {max(previews)}), full frame median {statistics.median(fulls)} ms (max {max(fulls)})")

        frames, generation = s["frames"], s["generation"]
        sigma = driver.find_element(By.ID, "sigma")
        old_sigma = float(sigma.get_attribute("value"))
        sigma.clear()
        sigma.send_keys(str(old_sigma * 3))
        before_relight = driver.execute_script(PIXELS)[2]
        driver.find_element(By.ID, "relight").click()
        s = wait_for(driver, lambda t: full_frame_after(frames)(t)
                     and t["last"].get("generation") == generation + 1, "the relit frame")
        check(driver.execute_script(PIXELS)[2] != before_relight, "a relight changes the frame")
    finally:
        if driver is not None:
            driver.quit()
        viewer.send_signal(signal.SIGINT)
        try:
            code = viewer.wait(timeout=30)
        except subprocess.TimeoutExpired:
            viewer.kill()
            fail("the viewer did not end on SIGINT")
    check(code == 0, f"Ctrl-C ends the viewer (exit {code})")


if __name__ == "__main__":
    main()
