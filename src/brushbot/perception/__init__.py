"""perception layer: content masks (VGG-16 pool3) and face detectors (MTCNN, Haar)."""
