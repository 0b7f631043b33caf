"""The scene the GPU traces: the segment table and the domain grid."""
