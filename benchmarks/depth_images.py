"""A sequence's depth images for the benchmark scripts (numpy and OpenCV): SEQ/depth0/data/<t_ns>.png
in metres, one frame kept at a time (the scripts read them in time order)."""
import os

import cv2
import numpy as np


class DepthImages:
    def __init__(self, sequence_dir, depth_scale):
        self._dir = os.path.join(sequence_dir, "depth0", "data")
        self._scale = depth_scale
        self._t = None
        self._image = None

    def image(self, t_ns):
        """The depth image of the frame at t_ns (metres, 0 = no reading), or None without one."""
        if t_ns != self._t:
            f = os.path.join(self._dir, f"{t_ns}.png")
            self._t = t_ns
            self._image = cv2.imread(f, cv2.IMREAD_UNCHANGED) / self._scale if os.path.exists(f) else None
        return self._image

    def window(self, t_ns, u, v, radius=2):
        """The (2 radius + 1)² window around pixel (u, v), clipped at the border, or None."""
        D = self.image(t_ns)
        if D is None:
            return None
        iu, iv = int(round(u)), int(round(v))
        return D[max(iv - radius, 0):iv + radius + 1, max(iu - radius, 0):iu + radius + 1]

    def at_edge(self, t_ns, u, v):
        """Whether the 5 x 5 window's valid readings span more than 10 % of their median (a depth
        discontinuity)."""
        w = self.window(t_ns, u, v)
        if w is None:
            return False
        w = w[w > 0]
        return len(w) > 0 and (w.max() - w.min()) > 0.1 * np.median(w)
