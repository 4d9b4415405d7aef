#!/usr/bin/python3
"""Writes the scenes' textures from scikit-image's data images (Debian's python3-skimage),
as grey PNGs: grey so that the coloured dots on the poster stay the only saturated hues
(perception/dots.h finds them by hue). Licences: LICENSES.md. Run from anywhere:
    /usr/bin/python3 models/textures/make_textures.py
The PNGs are committed; this records how they were made."""
import os

import numpy as np
import skimage.data
import skimage.io
from skimage.color import rgb2gray

HERE = os.path.dirname(os.path.abspath(__file__))

# name in the models -> scikit-image's function
SOURCES = {
    "poster_astronaut": "astronaut",   # public domain (NASA)
    "poster_coffee": "coffee",         # CC0 (Rachel Michetti)
    "floor_gravel": "gravel",          # CC0 (cc0textures.com, Gravel04)
    "object_brick": "brick",           # CC0 (cc0textures.com, Bricks25)
    "object_chelsea": "chelsea",       # CC0 (Stefan van der Walt)
}

for name, source in SOURCES.items():
    image = getattr(skimage.data, source)()
    grey = image if image.ndim == 2 else rgb2gray(image)
    if grey.dtype != np.uint8:
        grey = np.clip(np.round(grey * 255), 0, 255).astype(np.uint8)
    skimage.io.imsave(os.path.join(HERE, name + ".png"), grey, check_contrast=False)
    print(name, grey.shape)
