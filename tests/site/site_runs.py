"""The outside method whose toy runs become a submission bundle (see conftest.py)."""

#: The README's worked example, run by its module:factory target like any outside method.
OUTSIDE_TARGET = "examples.my_method.method:make"
OUTSIDE = "success-filtered-bc"
META = """\
method = "success-filtered-bc"
description = "Success-filtered BC: behaviour cloning on the successful episodes <b>only</b>"
contact = "https://example.org/contact"
url = "https://example.org/success-filtered-bc"
"""

