"""A URDF file from plain data, through yourdfpy: the write-out of ``nominal.urdf``.

:func:`ftic.robot.nominal_description` turns the nominal Pinocchio model into plain data;
:func:`urdf_text` builds yourdfpy's URDF objects from it and serialises them. This module imports
neither Pinocchio nor the rest of ftic, so the output worker (:mod:`ftic.outputs.worker`) can write
the
file with only yourdfpy loaded.
"""

from __future__ import annotations

from typing import Any


def urdf_text(description: dict[str, Any]) -> str:
    """The URDF text (UTF-8, pretty-printed, with an XML declaration) of ``description``:
    ``{"name", "links": [{"name", "inertial": None | {"origin", "mass", "inertia"}}],
    "joints": [{"name", "type", "parent", "child", "origin", "xyz", "rpy", "axis",
    "limit": None | {"effort", "velocity"[, "lower", "upper"]}}]}`` (4×4 origins, 3×3
    inertias). Joint origins are written from ``xyz``/``rpy`` as given."""
    from lxml import etree  # yourdfpy's XML library
    from yourdfpy import URDF
    from yourdfpy import urdf as y

    links = [
        y.Link(
            name=link["name"],
            inertial=None if link["inertial"] is None else y.Inertial(**link["inertial"]),
        )
        for link in description["links"]
    ]
    joints = [
        y.Joint(
            name=j["name"],
            type=j["type"],
            parent=j["parent"],
            child=j["child"],
            origin=j["origin"],
            **({} if j["axis"] is None else {"axis": j["axis"]}),
            **({} if j["limit"] is None else {"limit": y.Limit(**j["limit"])}),
        )
        for j in description["joints"]
    ]
    urdf = URDF(
        robot=y.Robot(name=description["name"], links=links, joints=joints),
        build_scene_graph=False,
        load_meshes=False,
    )
    xml = urdf.write_xml()
    by_name = {j["name"]: j for j in description["joints"]}
    for element in xml.iter("joint"):
        origin = element.find("origin")
        if origin is not None:
            joint = by_name[element.get("name")]
            origin.set("xyz", " ".join(repr(x) for x in joint["xyz"]))
            origin.set("rpy", " ".join(repr(a) for a in joint["rpy"]))
    # write_xml_string() drops its keyword arguments and gives ASCII bytes: serialise here
    text: bytes = etree.tostring(xml, xml_declaration=True, encoding="utf-8", pretty_print=True)
    return text.decode("utf-8")
