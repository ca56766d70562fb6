"""The shipped message packages: what `make ros` builds, laid out as rosidl expects."""

from __future__ import annotations

import re

import pytest

from rgbd_rbf.ros.build_interfaces import PACKAGES, _definitions, _source_tree, package_digest
from rgbd_rbf.ros.typestore import detection_typestore


@pytest.mark.parametrize("package", PACKAGES)
def test_cmakelists_lists_every_shipped_message(package):
    folder = _definitions(package)
    shipped = sorted(p.name for p in folder.glob("*.msg"))
    listed = sorted(re.findall(r"msg/(\w+\.msg)", (folder / "CMakeLists.txt").read_text()))
    assert listed == shipped
    assert f"<name>{package}</name>" in (folder / "package.xml").read_text()
    assert (folder / "NOTICE.md").is_file()


@pytest.mark.parametrize("package", PACKAGES)
def test_source_tree_has_msg_folder(package, tmp_path):
    src = _source_tree(package, tmp_path)
    assert (src / "CMakeLists.txt").is_file() and (src / "package.xml").is_file()
    assert sorted(p.name for p in (src / "msg").iterdir()) == sorted(
        p.name for p in _definitions(package).glob("*.msg")
    )


def test_digest_changes_with_the_definitions():
    assert package_digest("vision_msgs") != package_digest("tf2_msgs")


def test_tf2_msgs_fields_are_rosbags_own():
    # rosbags ships upstream's tf2_msgs: the shipped definition must have the same fields
    from rosbags.typesys import get_types_from_msg

    text = (_definitions("tf2_msgs") / "TFMessage.msg").read_text()
    ours = get_types_from_msg(text, "tf2_msgs/msg/TFMessage")["tf2_msgs/msg/TFMessage"]
    upstream = detection_typestore().fielddefs["tf2_msgs/msg/TFMessage"]
    assert [f[0] for f in ours[1]] == [f[0] for f in upstream[1]]
