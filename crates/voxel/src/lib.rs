//! Voxel grid and CPU voxelizer.
