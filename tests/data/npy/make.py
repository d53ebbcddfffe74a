"""Writes the NPY fixtures of tests/npy.rs with numpy (run here: python3 make.py)."""
import numpy as np
from numpy.lib import format as F

a = np.arange(6.).reshape(2, 3)
np.save('f8_c.npy', a)
np.save('f4_fortran.npy', np.asfortranarray(np.arange(6, dtype='<f4').reshape(2, 3)))
np.save('f8_big_endian.npy', np.arange(6.).reshape(3, 2).astype('>f8'))
np.save('f8_fortran_3d.npy', np.asfortranarray(np.arange(24.).reshape(2, 3, 4)))
np.save('i8.npy', np.array([0, 1, 2, 7], dtype='<i8'))
np.save('u4_big_endian.npy', np.array([0, 1, 2, 7], dtype='>u4'))
np.save('i4_negative.npy', np.array([0, -1], dtype='<i4'))
np.save('scalar.npy', np.array(2.5))
np.save('empty.npy', np.zeros((0, 2)))
np.save('structured.npy', np.zeros(2, dtype=[('x', '<f8'), ('y', '<f8')]))
np.save('complex.npy', np.zeros(2, dtype='<c16'))
with open('f8_v2.npy', 'wb') as f:
    F.write_array(f, a, version=(2, 0))
with open('f8_v3.npy', 'wb') as f:
    F.write_array(f, a, version=(3, 0))
