# torchrl's CSVLogger: one CSV per scalar under <run folder>/logs/.
kind: csv
dir: logs
