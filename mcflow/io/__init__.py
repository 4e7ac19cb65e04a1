"""Video and image-sequence input/output (PyAV, OpenCV)."""
from mcflow.io.sequence import (ImageSequenceReader, LayerWriter, PngSequenceWriter, open_frames,
                                unpremultiply, write_video)
from mcflow.io.video import VideoInfo, VideoReader, VideoWriter

__all__ = ["VideoInfo", "VideoReader", "VideoWriter", "ImageSequenceReader", "PngSequenceWriter",
           "LayerWriter", "unpremultiply", "open_frames", "write_video"]
