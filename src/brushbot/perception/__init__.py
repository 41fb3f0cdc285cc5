"""perception layer: content masks (VGG-16 pool3), face detectors (MTCNN, Haar), an ImageNet
backbone (MobileNetV2) for feature distances."""
