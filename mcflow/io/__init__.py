"""Video and image-sequence input/output (PyAV, OpenCV)."""
from mcflow.io.folder import ImageSequenceReader, fps_sidecars
from mcflow.io.pngseq import PngSequenceWriter
from mcflow.io.sequence import LayerWriter, open_frames, unpremultiply, write_video
from mcflow.io.video import VideoInfo, VideoReader, VideoWriter

__all__ = ["VideoInfo", "VideoReader", "VideoWriter", "ImageSequenceReader", "PngSequenceWriter",
           "LayerWriter", "unpremultiply", "open_frames", "write_video", "fps_sidecars"]
