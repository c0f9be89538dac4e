"""docs/objects.md's reference is generated from the schema: stale when a field changes."""

from __future__ import annotations

from rrg_cli.core.object_config import ObjectConfig
from rrg_cli.report import objects_doc


def test_the_committed_page_is_up_to_date():
    page = objects_doc.doc_path().read_text(encoding="utf-8")
    assert objects_doc.render(page) == page, "docs/objects.md is stale: run 'make docs'"


def test_every_field_is_described_and_documented():
    text = objects_doc.generated()
    for model, path in objects_doc._models(ObjectConfig):
        assert f"({model.__name__})" in text and (not path or f"### `{path}`" in text)
        for name, f in model.model_fields.items():
            if (model.__name__, name) in objects_doc.HIDDEN:
                continue
            assert f.description, f"{model.__name__}.{name} has no description"
            assert f"| `{name}` |" in text


def test_a_changed_description_makes_the_page_stale(monkeypatch):
    page = objects_doc.doc_path().read_text(encoding="utf-8")
    field = ObjectConfig.model_fields["mass"]
    monkeypatch.setattr(field, "description", "kilograms, changed")
    assert objects_doc.render(page) != page
