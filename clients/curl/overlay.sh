#!/usr/bin/env bash
# The overlay picture instead of the database, both ways the README shows: a raw body with
# `Accept: image/png`, and multipart with `?format=png`. Either is a PNG, RGB: the image at its size with the legend panel to its right.
source "$(dirname "${BASH_SOURCE[0]}")/_common.sh"

call POST /v1/plan -H 'Content-Type: image/png' -H 'Accept: image/png' \
  --data-binary "@$IMAGES/spoon.png"
expect_status 200
expect_type image/png
expect_request_id
expect_png
accept_bytes="$(wc -c <"$BODY")"

call POST '/v1/plan?format=png' -F "image=@$IMAGES/spoon.png"
expect_status 200
expect_type image/png
expect_png
# Same image, same default parameters: the same picture.
cmp -s "$BODY" "$WORK/body-1" || fail "$LABEL: the overlay differs from the one asked for with Accept: image/png"
ok "POST /v1/plan (Accept: image/png, ?format=png): 200 image/png, $accept_bytes bytes, identical"
