// requires: sf_cluster_corner
// Exact solid angle of texel (row, column) of a face of `size` texels a side, seen
// from the cube's centre (the same on every face).
float sf_cluster_texel_solid_angle(int row, int column, int size) {
    float scale = 2.0 / float(size);
    float x0 = float(column) * scale - 1.0;
    float y0 = float(row) * scale - 1.0;
    float x1 = x0 + scale;
    float y1 = y0 + scale;
    return sf_cluster_corner(x1, y1) - sf_cluster_corner(x0, y1)
         - sf_cluster_corner(x1, y0) + sf_cluster_corner(x0, y0);
}
