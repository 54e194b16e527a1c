"""/v1/analyze against docs/method.md section 5's known answers (closed forms), through the client."""

from __future__ import annotations

import math

import pytest

from drive import client_fixture

from graspd_client import Client, Contact


client = client_fixture()


def regular_triangle(side: float, s: float) -> list[Contact]:
    """One contact on every edge of a regular triangle centred on the origin, at fraction ``s``
    from each edge's start (the edges traversed in one rotational order), with the inward normal."""
    circumradius = side / math.sqrt(3.0)
    vertices = [
        (
            circumradius * math.cos(math.radians(90 + 120 * k)),
            circumradius * math.sin(math.radians(90 + 120 * k)),
        )
        for k in range(3)
    ]
    contacts = []
    for k in range(3):
        (ax, ay), (bx, by) = vertices[k], vertices[(k + 1) % 3]
        mx, my = (ax + bx) / 2.0, (ay + by) / 2.0
        norm = math.hypot(mx, my)
        point = (ax + s * (bx - ax), ay + s * (by - ay))
        contacts.append(Contact(point=point, inward_normal=(-mx / norm, -my / norm)))
    return contacts


def test_the_square_left_right_bottom_midpoints_close_with_epsilon_one_third(client: Client) -> None:
    contacts = [((-1.0, 0.0), (1.0, 0.0)), ((1.0, 0.0), (-1.0, 0.0)), ((0.0, 1.0), (0.0, -1.0))]
    result = client.analyze(contacts, mu=0.5, com=(0.0, 0.0), rho=1.0)
    assert result.force_closure and result.reason is None
    assert abs(result.epsilon_l1 - 1.0 / 3.0) < 1e-9
    assert result.focus is not None
    assert result.min_friction is not None and result.min_friction < 0.5
    assert result.request_id is not None


def test_the_square_two_bottom_one_top_closes_with_epsilon_mu(client: Client) -> None:
    contacts = [
        {"point": [-0.5, 1.0], "inward_normal": [0.0, -1.0]},
        {"point": [0.5, 1.0], "inward_normal": [0.0, -1.0]},
        {"point": [0.0, -1.0], "inward_normal": [0.0, 1.0]},
    ]
    result = client.analyze(contacts, mu=0.3, com=(0.0, 0.0), rho=1.0)
    assert result.force_closure
    assert abs(result.epsilon_l1 - 0.3) < 1e-9


def test_triangle_midpoints_do_not_close_without_friction_and_follow_mu_inradius_over_rho(
    client: Client,
) -> None:
    side = 1.0
    inradius = side / (2.0 * math.sqrt(3.0))
    circumradius = 2.0 * inradius
    midpoints = regular_triangle(side, 0.5)
    frictionless = client.analyze(midpoints, mu=0.0, com=(0.0, 0.0), rho=circumradius)
    assert not frictionless.force_closure
    assert frictionless.reason is not None and frictionless.epsilon_l1 == 0.0
    for mu, expected in ((0.3, 0.15), (0.5, 0.25)):
        result = client.analyze(midpoints, mu=mu, com=(0.0, 0.0), rho=circumradius)
        assert result.force_closure
        assert abs(result.epsilon_l1 - expected) < 1e-6, (mu, result.epsilon_l1)
        assert abs(result.epsilon_l1 - mu * inradius / circumradius) < 1e-6


def test_off_centre_triangle_contacts_close_only_above_the_closed_form_friction(client: Client) -> None:
    # Contacts at s = 0.1 along every edge of side L close iff mu > |s - 1/2| L / inradius.
    contacts = regular_triangle(2.0, 0.1)
    threshold = 0.4 * 2.0 / (2.0 / (2.0 * math.sqrt(3.0)))
    assert abs(threshold - 1.385641) < 1e-6
    below = client.analyze(contacts, mu=1.3, com=(0.0, 0.0))
    above = client.analyze(contacts, mu=1.5, com=(0.0, 0.0))
    assert not below.force_closure and above.force_closure
    assert above.min_friction is not None
    # min_friction is found to a relative 1e-7; 1e-5 leaves room for the closed form's rounding.
    assert abs(above.min_friction - threshold) < 1e-5 * threshold


def test_rho_defaults_to_the_largest_distance_from_com_to_a_contact(client: Client) -> None:
    contacts = [((-1.0, 0.0), (1.0, 0.0)), ((1.0, 0.0), (-1.0, 0.0)), ((0.0, 2.0), (0.0, -1.0))]
    default = client.analyze(contacts, mu=0.5, com=(0.0, 0.0))
    explicit = client.analyze(contacts, mu=0.5, com=(0.0, 0.0), rho=2.0)
    assert default.epsilon_l1 == explicit.epsilon_l1
    assert default.force_closure == explicit.force_closure
