"""Causeway's driving model (Li, Chan, Chen: "Who Make Drivers Stop?", IROS 2020).

Train with intervention on a Causeway dataset, export the ONNX graphs the Rust engine runs
(`docs/model-contract.md`), and evaluate go/stop and risk-object identification by
intervention. The package meets the rest of Causeway only through files: the dataset
directory it reads and the `.onnx` + `.card.json` it writes.
"""

__version__ = "0.1.0"
