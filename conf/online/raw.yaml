# Online embedding without the alignment (the control of online=align): the refitted
# images are used as they come.  Legend: <method>+raw.
mode: raw
every: 5
fresh: 300
