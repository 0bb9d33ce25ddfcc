"""What a figure a person looks at must show: checked on the PNG's pixels (used by several test files)."""
from pathlib import Path

import numpy as np
from matplotlib.image import imread


def assert_figure_has_content(path: Path) -> None:
    """A PNG of non-trivial size and pixel count, not one colour, with data drawn in it: more than 0.1 %
    of its pixels in saturated colours (the data lines; axes, text and the pale phase bands are not)."""
    size = path.stat().st_size
    assert size > 10_000, f"{path.name}: {size} bytes"
    rgb = imread(path)[..., :3]
    height, width = rgb.shape[:2]
    assert min(height, width) >= 300, f"{path.name}: {width} x {height} pixels"
    pixels = (rgb.reshape(-1, 3) * 255).round().astype(np.int32)
    colours, counts = np.unique((pixels[:, 0] << 16) | (pixels[:, 1] << 8) | pixels[:, 2], return_counts=True)
    background = colours[counts.argmax()]
    drawn = 1.0 - counts.max() / len(pixels)
    assert drawn > 0.02, f"{path.name}: {drawn:.2%} of the pixels differ from the background #{background:06x}"
    coloured = np.mean(pixels.max(axis=1) - pixels.min(axis=1) > 0.3 * 255)
    assert coloured > 1e-3, f"{path.name}: only {coloured:.3%} of the pixels are in colour: no data drawn?"
