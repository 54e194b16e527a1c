"""Schemathesis hooks for graspd: real images among the random bytes, so that some requests plan.

Random bytes exercise the refusals (415, 422, 400), but only a decodable image reaches the pipeline
and a 200 whose JSON is checked against the GraspDatabase schema. So every image body and part is
drawn from (for /v1/plan's `background` part too): the project's test images (tests/data/images, drawn by examples/test_images) as they
are, cut short, with one byte changed, or random bytes. Query strings and `params` parts are
sometimes dropped, so that a real image is not always refused for a random parameter. PNG answers
are checked to be PNGs.

Loaded by tests/schemathesis/run.sh through SCHEMATHESIS_HOOKS=hooks.
"""

import json
import pathlib

import schemathesis
from hypothesis import strategies as st

ROOT = pathlib.Path(__file__).resolve().parents[2]
SILHOUETTES = [p.read_bytes() for p in sorted((ROOT / "tests" / "data" / "images").glob("*.png"))]
PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"

# The calibration of tests/stereo/scene.rs, as JSON.
CALIBRATION = json.dumps({"fx": 500.0, "fy": 500.0, "cx": 160.0, "cy": 120.0, "baseline_m": 0.1})

real = st.sampled_from(SILHOUETTES)
cut_short = st.tuples(real, st.floats(0.0, 1.0)).map(lambda t: t[0][: int(len(t[0]) * t[1])])
one_byte_changed = st.tuples(real, st.integers(0, 1 << 20), st.integers(0, 255)).map(
    lambda t: t[0][: t[1] % len(t[0])] + bytes([t[2]]) + t[0][t[1] % len(t[0]) + 1 :]
)
image_bytes = st.one_of(real, cut_short, one_byte_changed, st.binary(max_size=2048))

# Raw bodies: the PNG and sniffed types get the mix; the other image types get PNGs too, which the
# server must refuse as content_type_mismatch (415), and random bytes.
for media_type in ["image/png", "application/octet-stream"]:
    schemathesis.openapi.media_type(media_type, image_bytes)
for media_type in ["image/jpeg", "image/bmp", "image/tiff", "image/x-portable-anymap"]:
    schemathesis.openapi.media_type(media_type, st.one_of(real, st.binary(max_size=2048)))


def negative(value):
    """Whether a drawn value is schemathesis's negative (schema-violating) data: it wraps those.

    Only positive values are swapped for real images, so that a request meant to break the schema
    still does (the negative_data_rejection check expects a 4xx for it).
    """
    return type(value).__name__ == "GeneratedValue"


# Three fingers on the sides of a square about the origin (the README's /v1/analyze example), at a
# drawn friction: contacts that can be analysed, so that /v1/analyze answers 200 too.
square_contacts = st.tuples(st.floats(0.01, 10.0), st.sampled_from([None, 1.0, 2.5])).map(
    lambda t: {
        "contacts": [
            {"point": [-1.0, 0.0], "inward_normal": [1.0, 0.0]},
            {"point": [1.0, 0.0], "inward_normal": [-1.0, 0.0]},
            {"point": [0.0, 1.0], "inward_normal": [0.0, -1.0]},
        ],
        "mu": t[0],
        "com": [0.0, 0.0],
        **({} if t[1] is None else {"rho": t[1]}),
    }
)


def real_images_in_form(path, body):
    """A body drawn by schemathesis, or for the image endpoints the same form with real images (and
    a calibration), for /v1/analyze contacts that can be analysed."""
    if not isinstance(body, dict):
        return st.just(body)
    if path == "/v1/analyze":
        return st.one_of(st.just(body), square_contacts)
    if path == "/v1/plan":
        return st.one_of(
            st.just(body),
            image_bytes.map(lambda image: {**body, "image": image}),
            real.map(lambda image: {"image": image}),
            # The background part (issue 14): the image as its own empty scene (same size, so the
            # plan runs), or another test image (mostly another size: 422 background_size_mismatch).
            st.tuples(real, real).map(lambda t: {"image": t[0], "background": t[1]}),
            real.map(lambda image: {"image": image, "background": image}),
        )
    if path in ("/v1/plan/stereo", "/v1/disparity"):
        extra = {"calibration": CALIBRATION} if path == "/v1/plan/stereo" else {}
        return st.one_of(
            st.just(body),
            real.map(lambda image: {**body, "left": image, "right": image}),
            real.map(lambda image: {"left": image, "right": image, **extra}),
        )
    return st.just(body)


@schemathesis.hook
def before_generate_body(ctx, strategy):
    """Multipart forms: sometimes real images in the image parts; /v1/analyze: sometimes real contacts."""
    path = ctx.operation.path
    return strategy.flatmap(lambda body: st.just(body) if negative(body) else real_images_in_form(path, body))


@schemathesis.hook
def before_generate_query(ctx, strategy):
    """The plan endpoints: sometimes no parameters but `format`, so that a real image plans."""
    path = ctx.operation.path
    if path not in ("/v1/plan", "/v1/plan/stereo", "/v1/disparity"):
        return strategy
    formats = ["png16", "color"] if path == "/v1/disparity" else ["json", "png"]
    plain = st.one_of(st.just({}), st.sampled_from(formats).map(lambda f: {"format": f}))
    return strategy.flatmap(lambda query: st.just(query) if negative(query) else st.one_of(st.just(query), plain))


@schemathesis.deserializer("image/png")
def png_answer(ctx, response):
    """A PNG answer must be a PNG; its schema is a binary string."""
    if not response.content.startswith(PNG_SIGNATURE):
        raise ValueError(f"an image/png answer does not start with the PNG signature: {response.content[:16]!r}")
    return response.content.decode("latin-1")
