"""graspd-client: a typed Python client for the graspd grasp-planning HTTP service.

>>> from graspd_client import Client
>>> with Client("http://127.0.0.1:8080") as client:          # doctest: +SKIP
...     db = client.plan("spoon.png", friction=0.4, best=3)
...     print(db.counts.objects_planned, db.best[0].object, db.best[0].quality)
"""

from ._version import __version__
from .client import DEFAULT_URL, CalibrationInput, Client, ContactInput, ImageInput, sniff_media_type
from .errors import GraspdError, GraspdTransportError
from .models import (
    AnalyzeResult,
    Calibration,
    Contact,
    ContourInfo,
    Counts,
    DisparityParams,
    ExcludedSegment,
    FrictionCone,
    Grasp,
    GraspContact,
    GraspDatabase,
    GraspLists,
    Health,
    ImageInfo,
    Plane,
    PlanParams,
    PlanWarning,
    Quality,
    Region,
    ResponseShapeError,
    SceneCounts,
    SceneGrasp,
    SceneObject,
    Segment,
    StereoDatabase,
    StereoInfo,
    StereoParams,
    StereoTimings,
    Timings,
)
from .png import DisparityMap, GrayImage, PngImage, decode_gray, png_size

__all__ = [
    "DEFAULT_URL",
    "AnalyzeResult",
    "Calibration",
    "CalibrationInput",
    "Client",
    "Contact",
    "ContactInput",
    "ContourInfo",
    "Counts",
    "DisparityMap",
    "DisparityParams",
    "ExcludedSegment",
    "FrictionCone",
    "Grasp",
    "GraspContact",
    "GraspDatabase",
    "GraspLists",
    "GraspdError",
    "GraspdTransportError",
    "GrayImage",
    "Health",
    "ImageInfo",
    "ImageInput",
    "Plane",
    "PlanParams",
    "PlanWarning",
    "PngImage",
    "Quality",
    "Region",
    "ResponseShapeError",
    "SceneCounts",
    "SceneGrasp",
    "SceneObject",
    "Segment",
    "StereoDatabase",
    "StereoInfo",
    "StereoParams",
    "StereoTimings",
    "Timings",
    "__version__",
    "decode_gray",
    "png_size",
    "sniff_media_type",
]
