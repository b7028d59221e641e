"""A condition's identity (names.MethodId): every name the configs make parses back to
itself, and the pairing rules (the base a variant varies, the raw readings a reduction
reduces) on hand-worked names."""

import itertools

import pytest

from embedrl.names import MethodId, method_name


@pytest.mark.parametrize("text, parts", [
    ("IBP.72", ("IBP", 72, None, ())),
    ("Isomap.24.2", ("Isomap", 24, 2, ())),
    ("Alloc.4", ("Alloc", 4, None, ())),
    ("Isomap.72.2+align", ("Isomap", 72, 2, ("align",))),
    ("KernelPCA.72.2+noise0.05", ("KernelPCA", 72, 2, ("noise0.05",))),
    ("Autoencoder.72.2+native+collect3", ("Autoencoder", 72, 2, ("native", "collect3"))),
    ("Isomap.120.2+of360", ("Isomap", 120, 2, ("of360",))),
])
def test_a_name_parses_into_its_parts_and_back(text, parts):
    m = MethodId.parse(text)
    assert (m.family, m.count, m.dim, m.variants) == parts
    assert str(m) == text


def test_a_learners_prefix_and_a_labels_tag_are_kept():
    m = MethodId.parse("PPO.IBP.72")
    assert (m.learner, m.family, m.count, str(m)) == ("PPO.", "IBP", 72, "PPO.IBP.72")
    tagged = MethodId.parse("Isomap.12.2 [default]")
    assert (tagged.tag, str(tagged), str(tagged.base)) == ("default", "Isomap.12.2 [default]",
                                                           "Isomap.12.2")


def test_the_pairing_rules_by_hand():
    assert str(MethodId.parse("Isomap.72.2+align").base) == "Isomap.72.2"
    assert str(MethodId.parse("Isomap.120.2+of360").raw) == "IBP.120"
    assert str(MethodId.parse("KernelPCA.24.5").raw) == "IBP.24"
    assert MethodId.parse("IBP.72").raw is None                  # no reduction
    assert MethodId.parse("Alloc.4").raw is None
    assert MethodId.parse("PPO.Isomap.72.2").raw is None         # a learner's run
    assert str(MethodId.parse("Isomap.72.10").at_dim(2)) == "Isomap.72.2"
    assert str(MethodId.parse("Autoencoder.24.2+native").without("native")) == \
        "Autoencoder.24.2"
    assert MethodId.parse("Isomap.72.2+collect3+of360").plain
    assert not MethodId.parse("Isomap.72.2+align").plain
    # the rules every report pairs by: a variant against its base, a reduction against raw
    assert str(MethodId.parse("Isomap.72.2+noise0.05").against("base")) == "Isomap.72.2"
    assert MethodId.parse("Isomap.72.2").against("base") is None   # varies nothing
    assert str(MethodId.parse("Isomap.120.2+of360").against("raw")) == "IBP.120"
    assert MethodId.parse("IBP.72+noise0.05").against("raw") is None
    with pytest.raises(ValueError, match="pairing rule 'sideways'"):
        MethodId.parse("IBP.72").against("sideways")


def test_every_name_the_configs_make_parses_back_to_itself():
    names = set()
    for embedding, sensors, dim, online, fault, optimizer, collection, of in itertools.product(
            ("identity", "isomap", "kpca", "pca"), (72, 24, 6), (2, 10), ("off", "align"),
            ("none", "noise", "dead"), ("cma", "pgpe"), (0, 3), (72, 360)):
        names.add(method_name(embedding, sensors, dim, online=online, fault=fault, p=0.1,
                              sigma=0.05, optimizer=optimizer, collection=collection,
                              collection_sensors=of))
    names.add(method_name("identity", 72, 2, policy="allocation", k=4))
    assert len(names) > 500
    for name in names:
        assert str(MethodId.parse(name)) == name


@pytest.mark.parametrize("bad", ["Isomap", "Isomap.x.2", "", "IBP."])
def test_what_is_not_a_name_is_refused_naming_it(bad):
    with pytest.raises(ValueError, match="is not a condition's name"):
        MethodId.parse(bad)


def test_native_is_the_embeddings_own_map_variant():
    assert MethodId.parse("Autoencoder.72.2+native").native
    assert MethodId.parse("Autoencoder.72.2+native+align").native
    assert not MethodId.parse("Autoencoder.72.2").native
    assert not MethodId.parse("Isomap.72.2+align").native
