"""Frame time of the browser viewer in headless Chromium (software WebGL: SwiftShader, so an upper bound
for a machine with a GPU): python3 bench/viewer_frames.py RUN.h5 [--frames 20].

Prints N, the spheres drawn, the time to lay out one state in JavaScript (matrices and colours of every
instance) and the milliseconds per frame while the bed turns."""
import argparse
import os
import sys
import time

sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "py"))

from selenium import webdriver  # noqa: E402
from selenium.webdriver.chrome.service import Service  # noqa: E402

from compacta.viewer import ViewerServer  # noqa: E402


def main():
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("recording")
    parser.add_argument("--frames", type=int, default=20)
    args = parser.parse_args()
    server = ViewerServer(args.recording, port=0).start()
    options = webdriver.ChromeOptions()
    for arg in ("--headless=new", "--no-sandbox", "--disable-dev-shm-usage", "--window-size=1200,800",
                "--use-angle=swiftshader", "--enable-unsafe-swiftshader"):
        options.add_argument(arg)
    driver = webdriver.Chrome(service=Service("/usr/bin/chromedriver"), options=options)
    try:
        driver.set_script_timeout(600)
        started = time.time()
        driver.get(server.url)
        while True:
            v = driver.execute_script("return window.compactaViewer")
            if v and (v.get("error") or (v.get("ready") and v.get("frames", 0) > 0)):
                break
            time.sleep(0.2)
        if v.get("error"):
            raise SystemExit(f"page error: {v['error']}")
        loaded = time.time() - started
        ms = driver.execute_script(f"return window.compactaViewer.benchmarkFrames({args.frames})")
        v = driver.execute_script("return window.compactaViewer")
        print(f"N = {v['summary']['n']}: {v['instanceCount']} spheres, {v['trianglesDrawn']} triangles per frame, "
              f"page ready in {loaded:.1f} s, layout {v['layoutMs']:.0f} ms, {ms:.0f} ms per frame "
              f"({args.frames} frames, SwiftShader)")
    finally:
        driver.quit()
        server.stop()


if __name__ == "__main__":
    main()
