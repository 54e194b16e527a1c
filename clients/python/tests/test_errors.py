"""Bad input through both clients: each problem+json answer of the real server arrives as one
GraspdError of its status's class with the README's status and code, the server's detail and the
request id."""

from __future__ import annotations

import pickle
from collections.abc import Callable
from typing import Any

import pytest
from drive import client_fixture, open_client
from imaging import CAL, Scene, png_gray16, rectangle_png
from support import RGBD_SCENES, SPOON_PNG, Server, metric_value

from graspd_client import (
    Client,
    GraspdConnectionError,
    GraspdError,
    GraspdStatusError,
    GraspdTransportError,
    PayloadTooLargeError,
)
from graspd_client.errors import STATUS_ERRORS

SQUARE = [((-1.0, 0.0), (1.0, 0.0)), ((1.0, 0.0), (-1.0, 0.0)), ((0.0, 1.0), (0.0, -1.0))]


# retries=0: a 4xx is never retried anyway; this keeps each case one request. One client (one
# connection) per case: the server refuses some requests before reading their bodies and then
# drops the connection, and a pooled connection reused by the next case could be the dropped one
# ("Server disconnected without sending a response", seen once in CI). Each case runs with both
# clients.
client = client_fixture(scope="function", timeout=30.0, retries=0)


def refused(call: Callable[..., object], status: int, code: str, *args: Any, **kwargs: Any) -> GraspdError:
    """``call(*args, **kwargs)`` raises GraspdError with this status and code, and a full problem."""
    with pytest.raises(GraspdError) as info:
        call(*args, **kwargs)
    e = info.value
    assert (e.status, e.code) == (status, code), repr(e)
    # Catchable by kind: the class of its status, a status error, never a transport error.
    assert type(e) is STATUS_ERRORS[status] and isinstance(e, GraspdStatusError), repr(e)
    assert not isinstance(e, GraspdTransportError)
    assert e.title and e.detail
    assert e.request_id is not None and e.problem["request_id"] == e.request_id
    assert e.problem["type"] == f"https://graspd.dev/problems/{code}"
    assert e.retry_after is None
    return e


def test_a_content_type_the_endpoint_does_not_take_is_415(client: Client) -> None:
    e = refused(client.plan, 415, "unsupported_media_type", SPOON_PNG, content_type="text/plain")
    assert "text/plain" in e.detail


def test_png_bytes_declared_as_jpeg_are_415_content_type_mismatch(client: Client) -> None:
    refused(client.plan, 415, "content_type_mismatch", SPOON_PNG, content_type="image/jpeg")


def test_an_empty_image_is_400(client: Client) -> None:
    refused(client.plan, 400, "empty_image", b"", content_type="image/png")


def test_a_truncated_png_is_422_undecodable(client: Client) -> None:
    data = SPOON_PNG.read_bytes()
    refused(client.plan, 422, "undecodable_image", data[: len(data) // 2])


def test_an_unknown_parameter_is_sent_and_refused_by_the_server_in_either_encoding(client: Client) -> None:
    for multipart in (False, True):
        e = refused(client.plan, 422, "unknown_parameter", SPOON_PNG, multipart=multipart, colour="red")
        assert "colour" in e.detail and "friction" in e.detail  # the message lists the known names


def test_out_of_range_and_nan_parameters_are_422_invalid_parameter(client: Client) -> None:
    for multipart in (False, True):
        for bad in ({"friction": -1}, {"friction": float("nan")}, {"best": 1.5}, {"segmentation": "magic"}):
            e = refused(client.plan, 422, "invalid_parameter", SPOON_PNG, multipart=multipart, **bad)
            assert next(iter(bad)) in e.detail


def test_max_triplets_over_the_servers_ceiling_is_422(client: Client) -> None:
    e = refused(client.plan, 422, "invalid_parameter", SPOON_PNG, max_triplets=100_000_000)
    assert "max_triplets" in e.detail


def test_a_mask_of_another_size_is_422(client: Client) -> None:
    mask = rectangle_png(10, 10, (2, 2, 8, 8))
    refused(client.plan, 422, "mask_size_mismatch", SPOON_PNG, mask=mask)


def test_format_is_chosen_by_the_method_and_refused_as_a_keyword_locally(client: Client) -> None:
    with pytest.raises(TypeError, match="format"):
        client.plan(SPOON_PNG, format="png")


def test_a_parameter_given_both_in_params_and_as_a_keyword_is_refused_locally(client: Client) -> None:
    with pytest.raises(TypeError, match="friction"):
        client.plan(SPOON_PNG, params={"friction": 0.3}, friction=0.4)


def test_analyze_with_mu_out_of_range_is_422_invalid_contacts(client: Client) -> None:
    # README and openapi.json say [0, 1000] (min_friction's search limit), and so does the server.
    for mu in (-0.5, 1000.5, 1e7):
        refused(client.analyze, 422, "invalid_contacts", SQUARE, mu=mu, com=(0, 0), rho=1)
    for mu in (0.0, 1000.0):
        assert client.analyze(SQUARE, mu=mu, com=(0, 0), rho=1).force_closure is (mu > 0)


def test_analyze_with_one_contact_or_a_zero_normal_is_422(client: Client) -> None:
    refused(client.analyze, 422, "invalid_contacts", SQUARE[:1], mu=0.5, com=(0, 0))
    zero = [*SQUARE[:2], ((0.0, 1.0), (0.0, 0.0))]
    refused(client.analyze, 422, "invalid_contacts", zero, mu=0.5, com=(0, 0))


def test_analyze_with_an_unknown_field_is_400_malformed_json(client: Client) -> None:
    refused(client.analyze, 400, "malformed_json", SQUARE, mu=0.5, com=(0, 0), weight=3)


def test_stereo_pairs_of_different_sizes_are_422(client: Client) -> None:
    left = Scene().render(0.0)
    small = rectangle_png(100, 100, (10, 10, 50, 50))
    refused(client.plan_stereo, 422, "stereo_size_mismatch", left, small, CAL)
    refused(client.disparity, 422, "stereo_size_mismatch", left, small)


def test_a_calibration_with_a_negative_baseline_or_an_unknown_field_is_422(client: Client) -> None:
    left, right = Scene().render(0.0), Scene().render(0.1)
    refused(client.plan_stereo, 422, "invalid_calibration", left, right, {**CAL, "baseline_m": -0.1})
    refused(client.plan_stereo, 422, "invalid_calibration", left, right, {**CAL, "skew": 0})
    refused(client.plan_stereo, 422, "invalid_calibration", left, right, "not a calibration")


TABLE = RGBD_SCENES / "table"


def test_a_depth_of_another_size_than_the_colour_is_422_depth_size_mismatch(client: Client) -> None:
    camera = TABLE / "camera.json"
    small = png_gray16(100, 80, 900)
    e = refused(client.plan_rgbd, 422, "depth_size_mismatch", TABLE / "rgb.png", small, camera)
    assert "100" in e.detail and "640" in e.detail


def test_a_colour_or_8_bit_depth_is_422_invalid_depth(client: Client) -> None:
    rgb, camera = TABLE / "rgb.png", TABLE / "camera.json"
    refused(client.plan_rgbd, 422, "invalid_depth", rgb, rgb, camera)
    refused(client.plan_rgbd, 422, "invalid_depth", rgb, rectangle_png(640, 480, (1, 1, 5, 5)), camera)


def test_a_camera_that_is_not_json_lacks_a_number_or_has_a_zero_focal_length_is_422_invalid_camera(
    client: Client,
) -> None:
    rgb, depth = TABLE / "rgb.png", TABLE / "depth.png"
    good = {"fx": 525.0, "fy": 525.0, "cx": 319.5, "cy": 239.5}
    no_cy = {"fx": 525.0, "fy": 525.0, "cx": 319.5}
    for camera in ("not json", {**good, "fx": 0.0}, no_cy, {"K": [1, 2, 3]}):
        refused(client.plan_rgbd, 422, "invalid_camera", rgb, depth, camera)


def test_disparity_takes_stereo_parameters_only(client: Client) -> None:
    left, right = Scene().render(0.0), Scene().render(0.1)
    e = refused(client.disparity, 422, "unknown_parameter", left, right, friction=0.5)
    assert "num_disparities" in e.detail
    refused(client.disparity, 422, "invalid_parameter", left, right, block_size=4)


def test_the_error_carries_the_request_id_that_was_sent_and_pickles(client: Client) -> None:
    e = refused(client.plan, 400, "empty_image", b"", content_type="image/png", request_id="bad-1")
    assert e.request_id == "bad-1"
    assert "empty_image" in str(e) and "bad-1" in str(e)
    copy = pickle.loads(pickle.dumps(e))
    assert (copy.status, copy.code, copy.detail, copy.request_id) == (400, "empty_image", e.detail, "bad-1")


BIG = b"\x89PNG\r\n\x1a\n" + bytes(2 * 1024 * 1024)


def test_a_body_over_max_body_bytes_is_413(limited_server: Server) -> None:
    with Client(limited_server.url, retries=0) as client:
        refused(client.plan, 413, "body_too_large", BIG)


def test_with_asyncio_a_body_over_max_body_bytes_is_refused_but_the_413_may_be_lost(
    limited_server: Server,
) -> None:
    """The server answers 413 before reading the whole body and closes the connection. The
    blocking client reads that answer; under asyncio the write error on the closed connection
    usually discards it (httpx's ReadError on a broken stream), so the AsyncClient raises a
    GraspdConnectionError more often than the 413. Either way the server refused the body: its
    metrics count one 413 for this request (retries=0)."""
    with open_client("async", limited_server.url, retries=0) as client:
        before = metric_value(client.metrics(), "graspd_http_requests_total", status="413")
        with pytest.raises((PayloadTooLargeError, GraspdConnectionError)) as info:
            client.plan(BIG)
        after = metric_value(client.metrics(), "graspd_http_requests_total", status="413")
    assert after - before == 1, info.value
    if isinstance(info.value, PayloadTooLargeError):
        assert info.value.code == "body_too_large"
