"""OBJ text as modelling packages write it, for the reading and writing tests."""

BLENDER_CUBE = """\
# Blender 4.1.1
# www.blender.org
mtllib cube.mtl
o Cube
v 1.000000 1.000000 -1.000000
v 1.000000 -1.000000 -1.000000
v 1.000000 1.000000 1.000000
v 1.000000 -1.000000 1.000000
v -1.000000 1.000000 -1.000000
v -1.000000 -1.000000 -1.000000
v -1.000000 1.000000 1.000000
v -1.000000 -1.000000 1.000000
vn -0.0000 1.0000 -0.0000
vn -0.0000 -0.0000 1.0000
vn -1.0000 -0.0000 -0.0000
vn -0.0000 -1.0000 -0.0000
vn 1.0000 -0.0000 -0.0000
vn -0.0000 -0.0000 -1.0000
vt 0.625000 0.500000
vt 0.875000 0.500000
vt 0.875000 0.750000
vt 0.625000 0.750000
vt 0.375000 0.750000
vt 0.625000 1.000000
vt 0.375000 1.000000
vt 0.375000 0.000000
vt 0.625000 0.000000
vt 0.625000 0.250000
vt 0.375000 0.250000
vt 0.125000 0.500000
vt 0.375000 0.500000
vt 0.125000 0.750000
s 0
usemtl Material
f 1/1/1 5/2/1 7/3/1 3/4/1
f 4/5/2 3/4/2 7/6/2 8/7/2
f 8/8/3 7/9/3 5/10/3 6/11/3
f 6/12/4 2/13/4 4/5/4 8/14/4
f 2/13/5 1/1/5 3/4/5 4/5/5
f 6/11/6 5/10/6 1/1/6 2/13/6
"""

#: The same cube written with negative (relative) indices, CRLF line ends,
#: groups and comments: the reader must give the same 8 vertices and the same faces.
RELATIVE_CUBE = (
    "# a cube with relative indices\r\n"
    "g box\r\n"
    "v 1 1 -1\r\nv 1 -1 -1\r\nv 1 1 1\r\nv 1 -1 1\r\n"
    "v -1 1 -1\r\nv -1 -1 -1\r\nv -1 1 1\r\nv -1 -1 1   # last vertex\r\n"
    "usemtl red\r\n"
    "f -8 -4 -2 -6\r\n"
    "f -5 -6 -2 -1\r\n"
    "f -1 -2 -4 -3\r\n"
    "f -3 -7 -5 -1\r\n"
    "f -7 -8 -6 -5\r\n"
    "f -3 -4 -8 -7\r\n"
)
