"""XML namespaces and prefixes of SSP 1.0, the OSP annotation and ehst's own annotation.

The prefixes are fixed on purpose: libcosim reads SSD files with Boost.PropertyTree, which
matches element names literally (``ssd:Component``, ``osp:FixedStepAlgorithm``), so an SSD
that used other prefixes for the same namespaces would be valid SSP but unreadable there.
"""

from __future__ import annotations

from xml.etree import ElementTree

SSD = "http://ssp-standard.org/SSP1/SystemStructureDescription"
SSC = "http://ssp-standard.org/SSP1/SystemStructureCommon"
SSV = "http://ssp-standard.org/SSP1/SystemStructureParameterValues"
OSP = "http://opensimulationplatform.com/SSP/OSPAnnotations"
EHST = "urn:ehst:ssp:scenario:1"

#: Annotation ``type`` of libcosim's algorithm annotation and of ours.
OSP_ANNOTATION = "com.opensimulationplatform"
EHST_ANNOTATION = "org.ehst.scenario"

PREFIXES = {"ssd": SSD, "ssc": SSC, "ssv": SSV, "osp": OSP, "ehst": EHST}

for _prefix, _uri in PREFIXES.items():
    ElementTree.register_namespace(_prefix, _uri)


def q(prefix: str, tag: str) -> str:
    """ElementTree's ``{namespace}tag`` for ``prefix:tag``."""
    return f"{{{PREFIXES[prefix]}}}{tag}"


def local(tag: str) -> str:
    """``tag`` without its ``{namespace}``."""
    return tag.rpartition("}")[2]


def fmt(value: float) -> str:
    """A float written so that it reads back exactly (shortest repr)."""
    return repr(float(value))
