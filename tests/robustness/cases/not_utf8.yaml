# expect: cannot read the file
l1: 0.5
description: ÿþ
